#!/usr/bin/env bash
# Installs the Debian packages flowlight needs at run time, where apt is there:
# EGL with Mesa's llvmpipe (the GL backend's headless context on a machine without a GPU),
# and Xvfb with xdotool and the X libraries GLFW needs (the classroom demo's window in tests).
# and Chromium (headless: a test opens make run's out/index.html and checks every image loads),
# with its headless shell and chromedriver (tests/test_docs_site.py opens every page of the
# documentation site through Selenium).
# Does nothing when they are all installed already (as a normal user it says so), or where
# there is no apt. A normal user with some missing: through sudo where it needs no password,
# else it stops, naming them and what to run as root.
# When another apt process holds apt's lock (a shared machine's unattended upgrade), it
# waits for it, saying so, up to FLOWLIGHT_APT_WAIT seconds (default 300).
set -eu
packages="libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libopengl0 libgl1 libglx-mesa0 xvfb xauth xdotool libxrandr2 libxinerama1 libxcursor1 libxi6 chromium chromium-headless-shell chromium-driver"
wait_limit=${FLOWLIGHT_APT_WAIT:-300}
poll=${FLOWLIGHT_APT_POLL:-10}
command -v dpkg-query >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 || {
    echo "system-deps: no apt here; install EGL and Mesa (llvmpipe) by hand for the GL backend"; exit 0; }
missing=""
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
    [ "$(id -u)" = 0 ] || echo "system-deps: the Debian packages are all installed; apt is not needed (nor root)"
    exit 0
fi
if [ "$(id -u)" = 0 ]; then sudo=""; elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then sudo="sudo -n"; else
    echo "system-deps: missing Debian packages:$missing; installing them needs root: run \`bash scripts/system-deps.sh\` as root" \
         "(or apt-get install --no-install-recommends$missing), then make again" >&2
    exit 1
fi

# apt-get "$@", waiting while another apt or dpkg process holds the lock
apt() {
    local start=$SECONDS waited out
    while :; do
        if out=$($sudo apt-get "$@" 2>&1); then
            return 0
        fi
        if ! printf '%s' "$out" | grep -qiE "could not get lock|unable to lock|unable to acquire"; then
            printf '%s\n' "$out" >&2
            return 1
        fi
        waited=$((SECONDS - start))
        if [ "$waited" -ge "$wait_limit" ]; then
            echo "system-deps: gave up after ${waited} s: another apt process still holds the lock ($(printf '%s' "$out" | grep -iE 'lock' | head -n 1))" >&2
            return 1
        fi
        echo "system-deps: another apt process holds the lock; waiting for it (${waited} s of ${wait_limit} s)"
        sleep "$poll"
    done
}

echo "system-deps: installing the Debian packages$missing"
export DEBIAN_FRONTEND=noninteractive
apt update -qq
apt install -y -qq --no-install-recommends $missing
echo "system-deps: done"
