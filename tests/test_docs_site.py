"""``make docs`` builds a documentation site that a browser shows whole: the README as
its front page, every ``docs/*.md`` and every lesson executed, each page opened in
headless Chromium (Debian's ``chromium-headless-shell``, driven through
``chromium-driver``'s chromedriver by Selenium), every internal link going to a page, file and anchor that exist, every
image loaded with a nonzero size.

The site is built from the lessons this session executed already (tests/conftest.py's
``executed``, which tests/test_lessons.py checks): they are not run again here.
Chromium is a hard dependency of this test (scripts/system-deps.sh installs it): a
missing one fails it, saying what to install."""

from __future__ import annotations

import importlib.util
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlsplit

import nbformat
import pytest

from flowlight.apps.lessons import lesson_files

ROOT = Path(__file__).resolve().parents[1]
LESSONS = lesson_files(ROOT / "lessons")
DOCS = sorted((ROOT / "docs").glob("*.md"))

_spec = importlib.util.spec_from_file_location("docs_site", ROOT / "scripts" / "docs_site.py")
docs_site = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(docs_site)

# Each page, once loaded: its anchors, its links (resolved by the browser) and its
# images, each waited for (a lazy one made eager) and measured as decoded.
PAGE_SCRIPT = """
const done = arguments[arguments.length - 1];
const images = [...document.images];
images.forEach(i => { i.loading = "eager"; });
Promise.all(images.map(i => i.decode().catch(() => null))).then(() => done({
    ids: [...document.querySelectorAll("[id]")].map(e => e.id)
        .concat([...document.querySelectorAll("a[name]")].map(e => e.name)),
    links: [...document.querySelectorAll("a[href]")].map(a => a.href),
    resources: [...document.querySelectorAll("link[href]")].map(l => l.href)
        .concat([...document.querySelectorAll("script[src], iframe[src]")].map(s => s.src)),
    images: images.map(i => ({src: i.currentSrc || i.src, ok: i.complete, width: i.naturalWidth, height: i.naturalHeight})),
    text: document.body.innerText,
}));
"""


HEADLESS_SHELL = Path("/usr/lib/chromium/chromium-headless-shell")
"""Chromium's headless shell, the binary itself: ``/usr/bin/chromium-headless-shell`` is
a script that runs it without ``exec``, so that chromedriver's quit would end the
script and leave the browser running. The shell is the full browser's engine without
its windowing: about half the CPU of ``chromium --headless`` on these pages."""


def browser_binaries() -> tuple[str, str]:
    """Chromium's headless shell and its WebDriver; the test fails, naming the Debian
    packages, without them."""
    driver = shutil.which("chromedriver")
    missing = [name for name, there in (("chromium-headless-shell", HEADLESS_SHELL.is_file()),
                                        ("chromium-driver", driver is not None)) if not there]
    if missing:
        pytest.fail(f"this test opens the site in headless Chromium: install the Debian package(s) {' and '.join(missing)} "
                    f"(bash scripts/system-deps.sh does, as root; looked for {HEADLESS_SHELL} and chromedriver on PATH)",
                    pytrace=False)
    return str(HEADLESS_SHELL), driver


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's pages (no network needed: every page is a file)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, driver = browser_binaries()
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for argument in ("--no-sandbox", "--disable-gpu", "--disable-software-rasterizer", "--disable-gpu-compositing",
                     "--disable-dev-shm-usage", "--no-first-run", "--disable-extensions", "--disable-background-networking",
                     "--disable-component-update", "--window-size=1280,800"):
        options.add_argument(argument)
    chrome = webdriver.Chrome(service=Service(driver), options=options)
    chrome.set_script_timeout(60)
    chrome.set_page_load_timeout(60)
    try:
        yield chrome
    finally:
        chrome.quit()


@dataclass
class Checked:
    """What the browser found on a site's pages."""

    pages: dict = field(default_factory=dict)  # page's path (relative to the site) -> what PAGE_SCRIPT returned
    problems: list = field(default_factory=list)
    external: set = field(default_factory=set)


def check_site(chrome, site: Path) -> Checked:
    """Open every HTML page of ``site`` and check each link and image: a link inside the
    site goes to a file there (a page's anchor to an element with that id), a link to a
    file outside the site is a problem (it breaks when the site moves), an image loaded
    with a nonzero size. Links to the web are collected, not followed (no network); a
    stylesheet, script or image from the web is a problem (the site reads offline)."""
    site = site.resolve()
    found = Checked()
    for page in sorted(p for p in site.rglob("*.html") if "_static" not in p.relative_to(site).parts):
        chrome.get(page.as_uri())
        found.pages[page.relative_to(site).as_posix()] = chrome.execute_async_script(PAGE_SCRIPT)
    for name, seen in found.pages.items():
        for image in seen["images"]:
            if not (image["ok"] and image["width"] > 0 and image["height"] > 0):
                found.problems.append(f"{name}: image {image['src'][:120]} did not load ({image['width']}x{image['height']})")
        for link in seen["links"] + seen["resources"] + [image["src"] for image in seen["images"]]:
            parts = urlsplit(link)
            if parts.scheme in ("http", "https", "mailto"):
                if link in seen["links"]:
                    found.external.add(link)
                else:
                    found.problems.append(f"{name}: loads {link} from the network")
                continue
            if parts.scheme in ("data", "javascript", "about"):
                continue
            if parts.scheme != "file":
                found.problems.append(f"{name}: link {link} (scheme {parts.scheme!r})")
                continue
            target = Path(unquote(parts.path))
            if not target.is_relative_to(site):
                found.problems.append(f"{name}: link {link} leaves the site")
            elif not target.is_file() or target.stat().st_size == 0:
                found.problems.append(f"{name}: link {link}: no such file in the site")
            elif parts.fragment and target.suffix == ".html":
                ids = found.pages.get(target.relative_to(site).as_posix(), {}).get("ids", [])
                if unquote(parts.fragment) not in ids:
                    found.problems.append(f"{name}: link {link}: no anchor #{parts.fragment} there")
    return found


@pytest.fixture(scope="module")
def site(executed, tmp_path_factory):
    """The site built as ``make docs`` builds it, from this session's executed lessons."""
    notebooks = tmp_path_factory.mktemp("notebooks")
    for path in LESSONS:
        nbformat.write(executed(path).notebook, notebooks / f"{path.stem}.ipynb")
    out = tmp_path_factory.mktemp("docs") / "site"
    index = docs_site.build(out, notebooks=notebooks)
    assert index == out / "index.html"
    return out


def test_every_page_is_there_and_every_link_and_image_works(site, browser):
    checked = check_site(browser, site)
    expected = {"index.html"} | {f"docs/{p.stem}.html" for p in DOCS} | {f"lessons/{p.stem}.html" for p in LESSONS}
    assert expected <= set(checked.pages), sorted(expected - set(checked.pages))
    assert not checked.problems, "\n".join(checked.problems[:40])
    front = checked.pages["index.html"]
    assert "Cheap and dirty irradiance volumes" in front["text"]
    for path in LESSONS:  # the front page leads to every lesson, and each shows its figures and claims
        page = (site / "lessons" / f"{path.stem}.html").as_uri()
        assert page in front["links"], f"the front page has no link to {path.stem}"
        seen = checked.pages[f"lessons/{path.stem}.html"]
        assert len(seen["images"]) >= 3, f"{path.stem}: {len(seen['images'])} images"
        assert "all claims hold" in seen["text"], path.stem
    for path in DOCS:
        assert (site / "docs" / f"{path.stem}.html").as_uri() in {link.split("#")[0] for p in checked.pages.values() for link in p["links"]}, path.name


def test_the_check_finds_a_broken_link_a_missing_anchor_and_an_image_that_does_not_load(browser, tmp_path):
    """The checker itself, on a planted two-page site: each fault is reported once."""
    (tmp_path / "site").mkdir()
    (tmp_path / "outside.html").write_text("<p>outside</p>")
    (tmp_path / "site" / "dot.png").write_bytes(bytes.fromhex(
        "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
        "1f15c4890000000d49444154789c6360f8ffff3f0005fe02fea7d605b10000000049454e44ae426082"))
    (tmp_path / "site" / "empty.png").write_bytes(b"")
    (tmp_path / "site" / "b.html").write_text('<h1 id="here">b</h1>')
    (tmp_path / "site" / "a.html").write_text(
        '<a href="b.html#here">fine</a> <a href="https://example.org/">web</a> <img src="dot.png">'
        '<a href="b.html#gone">anchor</a> <a href="c.html">page</a> <a href="../outside.html">out</a>'
        '<img src="empty.png"> <img src="missing.png"> <script src="https://example.org/x.js"></script>')
    checked = check_site(browser, tmp_path / "site")
    assert set(checked.pages) == {"a.html", "b.html"}
    assert checked.external == {"https://example.org/"}
    problems = sorted(checked.problems)
    assert len(problems) == 8, problems
    for expected in ("no anchor #gone", "c.html: no such file", "outside.html leaves the site", "empty.png did not load",
                     "missing.png did not load", "empty.png: no such file", "missing.png: no such file",
                     "loads https://example.org/x.js from the network"):
        assert sum(expected in p for p in problems) == 1, (expected, problems)
