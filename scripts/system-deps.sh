#!/usr/bin/env bash
# Installs the Debian packages flowlight needs at run time, where apt is there:
# EGL with Mesa's llvmpipe (the GL backend's headless context on a machine without a GPU),
# and Xvfb with xdotool and the X libraries GLFW needs (the classroom demo's window in tests).
# Does nothing when they are all installed already, or where there is no apt.
set -eu
packages="libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libopengl0 libgl1 libglx-mesa0 xvfb xauth xdotool libxrandr2 libxinerama1 libxcursor1 libxi6"
command -v dpkg-query >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 || {
    echo "system-deps: no apt here; install EGL and Mesa (llvmpipe) by hand for the GL backend"; exit 0; }
missing=""
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ]; then sudo=""; elif command -v sudo >/dev/null 2>&1; then sudo="sudo -n"; else
    echo "system-deps: missing Debian packages:$missing (run as root to install them)" >&2; exit 1; fi
echo "system-deps: installing$missing"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends $missing
