"""The built book as a reader's browser sees it: every page opened in headless Chromium
(Debian's, through playwright) served on 127.0.0.1, what a reader would see wrong collected
per page (``check_book_in_browser``), and full-page screenshots (``screenshots``). Nothing
leaves the machine."""

from __future__ import annotations

import contextlib
from pathlib import Path

from fb_core.booktools.build import ROOT

CHROMIUM = "/usr/bin/chromium"
#: The pages `make book` screenshots for a reviewer without a browser.
SCREENSHOT_PAGES = (
    "book/intro.html",
    "book/continuous_hyperparameters.html",
    "book/continuous_returns.html",
    "book/continuous_training.html",
    "book/theory.html",
    "book/claims.html",
)

#: A reference to a place outside the repository, which a reader who cloned it does not have
#: (docs/book-checks.md, "References outside the repository"). The same pattern checks every
#: tracked file (tests/test_docs.py) and every built page.
OUTSIDE_REF = r"(?<![\w.-])(?:\.\./)*shared[/]|\.\./paper[/]|\bshared\sfolder\b"  # [/], \s: not a hit itself
#: The example paths of a cluster's file system that docs/running-at-scale.md uses, left out of
#: OUTSIDE_REF (docs/book-checks.md).
CLUSTER_EXAMPLE_REF = r"(?<![\w.-])/shared[/]fb-[\w-]+"  # [/]: not a hit of OUTSIDE_REF itself

# Evaluated in each page: what a reader would see wrong. Output cells (.cell_output) and their
# tables/pre blocks wider than their box, text matching Warning/Traceback in outputs, the CSV
# links with the columns the page names, images that did not load, code inputs shown unfolded,
# markdown table syntax that was not rendered (a row separator |---| or, after the smartquotes
# pass, |—|), absolute paths in the visible text (any, not only the build machine's), references
# to places outside the repository (OUTSIDE_REF, passed in) and links or sources that point at
# the file system; and each figure's folded provenance (origins.figure_html): its rungs, the
# rungs its caption names and its summary line.
_PAGE_CHECK_JS = r"""([outsideRef, clusterRef]) => {
  const outs = Array.from(document.querySelectorAll('.cell_output'));
  const overflow = [];
  for (const o of outs) {
    for (const el of [o, ...o.querySelectorAll('pre, table, img, .output')]) {
      if (el.scrollWidth > el.clientWidth + 1 && getComputedStyle(el).overflowX !== 'visible' ||
          el.getBoundingClientRect().right > o.getBoundingClientRect().right + 1) {
        overflow.push((el.tagName + ': ' + (el.innerText || el.src || '').slice(0, 60)).trim()); break; }
    }
  }
  const noisy = outs.map(o => o.innerText).filter(t => /Warning|Traceback/.test(t)).map(t => t.slice(0, 200));
  const csv = Array.from(document.querySelectorAll('a.fb-csv')).map(a => ({href: a.href, kind: a.dataset.kind || 'rows',
                                                                         columns: (a.dataset.columns ||
                                                                                   '').split(',')}));
  const text = document.body.innerText;
  const rawTables = (text.match(/\|\s*[-\u2012\u2013\u2014:]+\s*\|/g) || []).slice(0, 5);
  const paths = Array.from(text.matchAll(/(?:^|[\s(\[{'"=,;])((?:\/[A-Za-z0-9_.+~-]+){2,}\/?)/g)).map(m => m[1])
    .concat(text.match(/\b[A-Za-z]:\\[^\s]+/g) || []).slice(0, 5);
  const outside = (text.replace(new RegExp(clusterRef, 'gi'), '').match(new RegExp(outsideRef, 'gi')) ||
                   []).slice(0, 5);
  const fileLinks = Array.from(document.querySelectorAll('[href],[src]')).map(e => e.getAttribute('href') ||
                                                                                   e.getAttribute('src'))
    .filter(v => /^(\/(?!\/)|file:)/i.test(v)).slice(0, 5);
  const inputs = Array.from(document.querySelectorAll('.cell .cell_input'));
  const shown = inputs.filter(i => i.checkVisibility ? i.checkVisibility() : i.offsetParent !== null)
    .map(i => i.innerText.slice(0, 80));
  const docWide = document.documentElement.scrollWidth > document.documentElement.clientWidth + 1;
  const card = document.querySelector('table.fbsc');
  // tables wider than the text column they sit in (read at a phone's width: a table that scrolls sideways)
  const article = document.querySelector('article') || document.querySelector('main') || document.body;
  const col = article.getBoundingClientRect();
  const wideTables = Array.from(article.querySelectorAll('table')).filter(t => {
    const r = t.getBoundingClientRect();
    const box = (t.closest('.cell_output') || t.parentElement || article).getBoundingClientRect();  // the column
    return r.width > 0 && (r.right > Math.min(col.right, box.right) + 1 || r.width > box.width + 1);
  }).map(t => (t.querySelector('caption') ? t.querySelector('caption').innerText : t.innerText).slice(0, 60));
  // table cells squeezed below a readable width (a header or number broken a letter or two a line on a phone)
  const squeezed = Array.from(article.querySelectorAll('table td, table th')).filter(c => {
    const w = c.getBoundingClientRect().width, t = (c.innerText || '').trim();
    const longest = Math.max(0, ...t.split(/\s+/).map(x => x.length));
    return w > 0 && longest >= 5 && w < 44;
  }).slice(0, 5).map(c => (c.innerText || '').trim().slice(0, 30));
  // sections with a heading and nothing under it
  const emptySections = Array.from(article.querySelectorAll('section')).filter(sec => {
    const h = sec.querySelector(':scope > h1, :scope > h2, :scope > h3, :scope > h4');
    if (!h) return false;
    const rest = Array.from(sec.children).filter(c => c !== h && !c.matches('span[id], a.headerlink'));
    return rest.every(c => !c.innerText.trim() && !c.querySelector('img, svg, table, iframe'));
  }).map(sec => sec.querySelector('h1, h2, h3, h4').innerText.slice(0, 60));
  return {scorecard_top: card ? card.getBoundingClientRect().top + window.scrollY : null,
          page_height: document.documentElement.scrollHeight,
          overflow, noisy, csv, raw_markdown_tables: rawTables, absolute_paths: paths, outside_refs: outside,
          file_links: fileLinks, wide_tables: wideTables, squeezed_cells: squeezed, empty_sections: emptySections,
          code_cells: inputs.length, code_shown: shown, page_scrolls_sideways: docWide,
          provenance: document.querySelectorAll('.fb-provenance').length,
          captions: document.querySelectorAll('.fb-caption').length,
          figure_provenance: Array.from(document.querySelectorAll('details.fb-figprov')).map(d => {
            const cap = d.previousElementSibling, summary = d.querySelector('summary');
            return {rungs: (d.dataset.rungs || '').split(',').filter(x => x),
                    caption_rungs: cap && cap.classList.contains('fb-caption') ?
                      Array.from(cap.querySelectorAll('code')).map(c => c.innerText) : [],
                    summary: summary ? summary.innerText : '', link: !!(summary && summary.querySelector('a.fb-prov')),
                    height: d.getBoundingClientRect().height};
          }),
          figures: Array.from(document.querySelectorAll('.cell_output img')).length,
          // a page's figures (not folded ones): the width each is shown at against its own (issue 39's phone box)
          figure_widths: Array.from(document.querySelectorAll('div.cell_output > img')).map(i => ({
            src: (i.getAttribute('src') || '').slice(-40), natural: i.naturalWidth,
            shown: i.getBoundingClientRect().width,
            box: i.parentElement.getBoundingClientRect().width}))};
}"""


def _serve(html_dir: Path):
    import functools
    import http.server
    import threading

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *a):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(html_dir)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


_BROWSER_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@contextlib.contextmanager
def _book_browser(html_dir: Path, chromium: str, width: int):
    """The built book served on 127.0.0.1 and one headless Chromium page at `width` px:
    yields (page, base URL); closes both."""
    from playwright.sync_api import sync_playwright

    server, base = _serve(html_dir)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, headless=True, args=_BROWSER_ARGS)
            try:
                yield browser.new_page(viewport={"width": width, "height": 900}), base
            finally:
                browser.close()
    finally:
        server.shutdown()


def _open(page, url: str, timeout_ms: int):
    """Load `url`, wait for the network to go quiet (softly: on a loaded machine it may not)
    and for MathJax to finish. Returns (response, number of math elements)."""
    resp = page.goto(url, wait_until="load", timeout=timeout_ms)
    try:  # index.html redirects to the root page
        page.wait_for_load_state("networkidle", timeout=15000)
    except Exception:  # noqa: BLE001 - playwright's TimeoutError: the load event has fired
        page.wait_for_load_state("load", timeout=timeout_ms)
    n_math = page.evaluate("document.querySelectorAll('.math').length")
    # MathJax 3: wait for its startup promise; a page with math but without MathJax (Sphinx
    # loads it only where a page's own content has math: math in another page's title, shown
    # in the sidebar, is not typeset) is reported by the typeset count instead of waited for
    if n_math and page.evaluate("typeof window.MathJax !== 'undefined'"):
        page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=timeout_ms)
        page.evaluate("MathJax.startup.promise")
    return resp, n_math


def check_book_in_browser(
    html_dir: Path | None = None, chromium: str = CHROMIUM, timeout_ms: int = 120000, width: int = 1280
) -> list[dict]:
    """Open every page of the built book in headless Chromium at `width` px (served on
    127.0.0.1) and report, per page: whether it loaded, the images that did not load
    (naturalWidth == 0), the number of math elements and how many of them MathJax typeset, the
    requests that left the machine, and what `_PAGE_CHECK_JS` finds (overflowing outputs,
    Warning/Traceback text, CSV links with their kind and named columns, fetched, code inputs
    not folded, raw markdown table text, absolute paths, references outside the repository,
    links into the file system, the page's height and where its scorecard table starts, in px
    from the top; None without one).
    Uses Debian's chromium through playwright; nothing leaves the machine."""
    html_dir = Path(html_dir or ROOT / "_build" / "html")
    pages = sorted(
        p.relative_to(html_dir).as_posix()
        for p in html_dir.glob("**/*.html")
        if p.name not in ("genindex.html", "search.html") and "_static" not in p.parts
    )
    report = []
    with _book_browser(html_dir, chromium, width) as (page, base):
        external = []
        page.on(
            "request",
            lambda r: external.append(r.url) if not r.url.startswith(base) and not r.url.startswith("data:") else None,
        )
        for rel in pages:
            external.clear()
            resp, n_math = _open(page, base + rel, timeout_ms)
            typeset = page.evaluate("document.querySelectorAll('.math mjx-container, mjx-container').length")
            broken = page.evaluate(
                "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
            )
            n_img = page.evaluate("document.images.length")
            checks = page.evaluate(_PAGE_CHECK_JS, [OUTSIDE_REF, CLUSTER_EXAMPLE_REF])
            for link in checks["csv"]:  # fetch each CSV as the reader's browser would
                r = page.request.get(link["href"])
                link["status"] = r.status
                link["text"] = r.text() if r.ok else ""
            report.append(
                {
                    "page": rel,
                    "final_url": page.url[len(base) :],
                    "status": resp.status if resp else None,
                    "images": n_img,
                    "broken_images": broken,
                    "math": n_math,
                    "typeset": typeset,
                    "external_requests": list(external),
                    **checks,
                }
            )
    return report


def screenshots(
    html_dir: Path | None = None,
    out_dir: Path | None = None,
    pages=SCREENSHOT_PAGES,
    chromium: str = CHROMIUM,
    width: int = 1280,
    log=print,
) -> list[Path]:
    """Full-page PNG screenshots of `pages` at `width` px into _build/screenshots/ (for a
    reviewer without a browser). Returns the files written; none when chromium is missing."""
    html_dir = Path(html_dir or ROOT / "_build" / "html")
    out_dir = Path(out_dir or ROOT / "_build" / "screenshots")
    if not Path(chromium).exists():
        log(f"no screenshots: {chromium} is missing (`make sysdeps` installs it)")
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with _book_browser(html_dir, chromium, width) as (page, base):
        for rel in pages:
            if not (html_dir / rel).exists():
                continue
            _open(page, base + rel, 120000)
            path = out_dir / (Path(rel).stem + ".png")
            page.screenshot(path=str(path), full_page=True)
            written.append(path)
    log(
        f"{len(written)} screenshots at {width} px in "
        f"{out_dir.relative_to(ROOT) if out_dir.is_relative_to(ROOT) else out_dir}"
    )
    return written
