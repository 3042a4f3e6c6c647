"""Open every page of the built HTML book in headless Chromium and report what a reader would see
go wrong: math left as raw TeX, missing images, error output or tracebacks, remote requests.

    python tests/browser_check.py book/_build/html

prints one line per problem and exits 1, or prints "N pages checked, no problems" and exits 0.

Chromium is driven with Playwright's synchronous API (playwright, pinned in environment.txt), which
launches Debian's chromium executable: Playwright's own browser downloads are never used.  One
browser serves all pages, in one tab emptied to about:blank between pages (a new tab after a page
that timed out), each page with listeners of its own, so its network log is its own.  All name
resolution is mapped to NOTFOUND, so a page that reaches for the network is reported and never
actually reaches it.

A page fails if, once it has loaded and MathJax 3 has finished typesetting:

* raw TeX: an element of class ``math`` has no ``mjx-container`` inside, or text outside
  ``pre``/``code`` (and outside ``.math``, already covered; collapsed content included) still
  contains ``\\(``, ``\\[``, ``$$`` or ``\\begin{``;
* MathJax error: an error node (``mjx-merror`` / ``[data-mjx-error]``), or an undefined macro
  (which MathJax's noundefined extension shows as red text, not as an error node);
* missing image: an ``<img>`` is complete with ``naturalWidth == 0``, or an image request failed;
* error output: a myst-nb error/stderr output (myst-nb 1.x renders them as
  ``<div class="output traceback ...">`` and ``<div class="output stderr ...">`` inside
  ``div.cell_output``, see ``myst_nb/core/render.py``), a docutils system message, or the text
  "Traceback (most recent call last)" anywhere else on the page;
* remote request: any request whose scheme is not file:, data:, blob:, about:, chrome:, devtools:
  (hyperlinks are not requests and are fine);
* failed resource: any other local resource (script, stylesheet, font, ...) that failed to load;
* wider than its column: an element of the page's text column (the article, else the body) whose
  content runs past its own box (a ``pre`` that scrolls or clips, a display formula) or that runs
  past the column's right edge, at the 1280 px viewport. Exempt is what cannot be reflowed: source
  code (code cell inputs and code blocks outside outputs, whose line breaks carry meaning) and a
  display formula in a box that scrolls (MathJax 3 does not break lines); margin content and
  screen-reader-only boxes too. Printed outputs are not exempt: they can wrap;
* broken word in a table cell: a run of letters or digits in a ``td``/``th`` split across two
  lines between two letters or digits (breaks at spaces, hyphens, dashes and slashes are fine);
* timeout: the page did not load, or MathJax did not finish, within the timeout, or the page
  stopped answering (a script stuck in a loop).

With --js-errors (js_errors=True) uncaught JavaScript exceptions are problems too; they are not by
default, since every page of a Jupyter Book 1.x build currently declares THEBE_JS_URL twice.
The page checked stays the file asked for: a navigation its document starts (Sphinx's index.html
is a meta refresh) is cancelled, the page it leads to is checked on its own (a remote one is a
remote request).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import time
import urllib.parse
import urllib.request
from pathlib import Path

from playwright.sync_api import Page, Request, sync_playwright
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

DEFAULT_TIMEOUT = 20.0  # seconds, for loading a page and, separately, for MathJax
MAX_PER_KIND = 10  # problem lines of one kind per page; the rest are counted
SKIP_DIRS = frozenset({"_static", "_sources", "_images"})
LOCAL_SCHEMES = frozenset({"file", "data", "blob", "about", "chrome", "devtools"})
INSTALL_HINT = (
    "install Debian's chromium package (as root: apt-get update && "
    "apt-get install -y --no-install-recommends chromium; or run .ci/ensure-chromium)"
)
# Playwright already passes --headless, --no-sandbox (chromium_sandbox=False), --no-first-run,
# --disable-background-networking, --disable-component-update, --disable-extensions, ... (see
# chromiumSwitches in playwright-core); these are the switches it does not add.
CHROMIUM_ARGS = ["--disable-gpu", "--disable-quic", "--host-resolver-rules=MAP * ~NOTFOUND"]
VIEWPORT = {"width": 1280, "height": 1024}  # decides which lazy images start loading by themselves
ANSWER_GRACE = 2.0  # seconds an in-page check may overrun its own time limit before the page counts as hung


class BrowserError(RuntimeError):
    """Chromium could not be started, or died."""


# --------------------------------------------------------------------------- in-page checks
# Resolves when MathJax 3 has typeset the page (or there is nothing to wait for).  Returns
# "typeset", "absent" (page loads no MathJax), "not-loaded" (a MathJax script is referenced but
# MathJax never started), "timeout" or "error: <message>".
WAIT_MATHJAX_JS = r"""
(async (timeoutMs) => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const start = Date.now();
  const referenced = () => [...document.scripts].some(s => /mathjax/i.test(s.src || ''));
  for (;;) {
    const mj = window.MathJax;
    if (mj && mj.startup && mj.startup.promise) {
      const left = Math.max(0, timeoutMs - (Date.now() - start));
      return await Promise.race([
        mj.startup.promise.then(() => 'typeset', e => 'error: ' + ((e && e.message) || e)),
        sleep(left).then(() => 'timeout'),
      ]);
    }
    if (!referenced()) return 'absent';
    // The load event has fired, so a deferred/async MathJax script has run by now; allow a
    // short grace for one injected later, then give up rather than wait the whole timeout.
    if (Date.now() - start > Math.min(2000, timeoutMs)) return 'not-loaded';
    await sleep(50);
  }
})
"""

# Run in the checked tab's documents before their own scripts: cancels every navigation the
# top-level document starts (a meta refresh, a script setting location, a form, a link clicked),
# through the Navigation API, and notes where it led.  The navigation that loads the page is the
# browser's own, which no document sees.  (Going back in history cannot be cancelled.)
STAY_JS = r"""
if (window === window.top && window.navigation) {
  window.__browserCheckBlocked = [];
  navigation.addEventListener('navigate', e => {
    if (!e.cancelable) return;
    e.preventDefault();
    window.__browserCheckBlocked.push(e.destination.url);
  });
}
"""

# Inspects the typeset DOM; returns a JSON-able dict of findings.  Waits at most imageWaitMs for
# images still loading.
INSPECT_JS = r"""
(async (imageWaitMs) => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const snip = (s, n = 100) => (s || '').replace(/\s+/g, ' ').trim().slice(0, n);
  const desc = el => el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
    [...el.classList].slice(0, 3).map(c => '.' + c).join('');
  const out = {rawMath: [], mathErrors: [], texText: [], images: [], errorOutputs: [], tooWide: [], brokenWords: [],
               tracebacks: 0, tracebacksInOutputs: 0, tracebackSnippet: '',
               blockedNavigations: window.__browserCheckBlocked || []};
  const body = document.body;
  if (!body) return out;

  // (a) math left as raw TeX, MathJax errors
  for (const el of document.querySelectorAll('.math')) {
    if (el.closest('mjx-container')) continue;
    if (!el.querySelector('mjx-container')) out.rawMath.push(desc(el) + ': ' + snip(el.textContent));
  }
  for (const el of document.querySelectorAll('mjx-merror, [data-mjx-error]')) {
    // (skip the copy MathJax keeps for screen readers in mjx-assistive-mml)
    if (el.parentElement && el.parentElement.closest('mjx-merror, [data-mjx-error], mjx-assistive-mml')) continue;
    out.mathErrors.push(snip(el.getAttribute('data-mjx-error') || el.textContent));
  }
  // An undefined macro is no error node: MathJax's noundefined extension shows it as red text
  // (an mtext with mathcolor red).  Find those in MathJax's internal MathML of each formula.
  try {
    for (const item of window.MathJax.startup.document.math) {
      item.root.walkTree(node => {
        if (!node.isKind('mtext') || node.attributes.get('mathcolor') !== 'red') return;
        const text = node.childNodes.map(c => (c.getText ? c.getText() : '')).join('');
        if (text.startsWith('\\'))
          out.mathErrors.push('undefined control sequence ' + snip(text) + ' in: ' + snip(item.math));
      });
    }
  } catch (e) { /* no MathJax on this page, or a version without this internal API */ }
  const SKIP = 'pre, code, kbd, samp, tt, script, style, noscript, template, textarea, ' +
               '.math, mjx-container';
  const TEX = /\\\(|\\\[|\$\$|\\begin\{/;
  const walker = document.createTreeWalker(body, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const t = n.nodeValue;
    if (!t || !TEX.test(t)) continue;
    const p = n.parentElement;
    if (p && p.closest(SKIP)) continue;
    const i = t.search(TEX);
    out.texText.push((p ? desc(p) : '#text') + ': ' + snip(t.slice(Math.max(0, i - 30))));
  }

  // (b) images: make lazy ones load, then look for broken ones
  const imgs = [...document.images];
  await Promise.race([
    Promise.all(imgs.filter(i => !i.complete).map(i => {
      i.loading = 'eager';
      return i.decode().catch(() => {});
    })),
    sleep(imageWaitMs),
  ]);
  for (const img of imgs) {
    const url = img.currentSrc || img.src || '';
    if (!img.complete) { out.images.push({url, src: img.getAttribute('src') || '', why: 'still loading'}); continue; }
    if (img.naturalWidth !== 0) continue;
    if (/\.svg([?#]|$)/i.test(url)) {  // an SVG without intrinsic size can report 0
      try { await img.decode(); continue; } catch (e) {}
    }
    out.images.push({url, src: img.getAttribute('src') || '', why: url ? 'naturalWidth is 0' : 'no src'});
  }

  // (c) error output and tracebacks
  const ERR = '.output.traceback, .output.stderr, .output.error, ' +
              '.cell_output .traceback, .cell_output .stderr, .cell_output .error, ' +
              '.output_stderr, .output_error, .system-message';
  const errEls = [...document.querySelectorAll(ERR)].filter(
    el => !(el.parentElement && el.parentElement.closest(ERR)));
  for (const el of errEls) {
    const lines = (el.textContent || '').split('\n').map(s => s.trim()).filter(Boolean);
    const pick = lines.find(l => /Error|Exception|Warning|Traceback/.test(l)) || lines[0] || '';
    out.errorOutputs.push(desc(el) + ': ' + snip(pick));
  }
  const PHRASE = 'Traceback (most recent call last)';
  const textOf = root => {
    let s = '';
    const w = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
    for (let n = w.nextNode(); n; n = w.nextNode()) {
      const p = n.parentElement;
      if (p && p.closest('script, style, noscript, template')) continue;
      s += n.nodeValue;
    }
    return s;
  };
  const count = s => s.split(PHRASE).length - 1;
  const all = textOf(body);
  out.tracebacks = count(all);
  out.tracebacksInOutputs = errEls.reduce((k, el) => k + count(textOf(el)), 0);
  if (out.tracebacks) out.tracebackSnippet = snip(all.slice(Math.max(0, all.indexOf(PHRASE) - 40)), 120);

  // (d) an element wider than its column: its content runs past its own box (a scrolled or
  // clipped <pre>, a display formula), or the element runs past the column's right edge
  const column = document.querySelector('article.bd-article, .bd-article, [role="main"], main') || body;
  const colStyle = getComputedStyle(column);
  const colRect = column.getBoundingClientRect();
  const colRight = Math.min(colRect.right, document.documentElement.clientWidth) - (parseFloat(colStyle.paddingRight) || 0);
  const EXEMPT = 'aside, .margin, .sidebar, .headerlink, .cell_input, .sr-only, .visually-hidden, ' +
                 'script, style, noscript, template, mjx-assistive-mml';
  const reported = [];
  for (const el of column.querySelectorAll('*')) {
    const tag = el.tagName.toLowerCase();
    if (tag.startsWith('mjx-') && tag !== 'mjx-container') continue;   // MathJax's own nodes: the formula is one element
    if (el.closest(EXEMPT) || reported.some(r => r.contains(el))) continue;
    // source code (line breaks carry meaning) outside printed outputs is not reflowed
    if (el.closest('div[class*="highlight-"]') && !el.closest('.cell_output, .output')) continue;
    const r = el.getBoundingClientRect();
    if (r.width <= 2 || r.height <= 2) continue;   // hidden, or a screen-reader-only box
    const style = getComputedStyle(el);
    // an inline box has no clientWidth of its own (0), and overflow does not apply to it
    let clips = style.display !== 'inline' && /auto|scroll|hidden|clip/.test(style.overflowX);
    // a display formula in a box that scrolls: MathJax 3 cannot break it, and the reader can scroll
    if (clips && /auto|scroll/.test(style.overflowX) && el.matches('div.math, .math.output, mjx-container[display="true"]')) clips = false;
    // how far the content runs past the box: for a formula, its typeset glyphs (mjx-math; the
    // screen-reader copy MathJax keeps beside them is clipped to a pixel but counts in scrollWidth)
    let past = 0;
    if (clips) {
      const glyphs = el.querySelectorAll('mjx-math');
      if (glyphs.length && !el.querySelector('pre')) {
        const inner = el.getBoundingClientRect().right - (parseFloat(style.paddingRight) || 0);
        past = Math.max(...[...glyphs].map(g => g.getBoundingClientRect().right)) - inner;
      } else {
        past = el.scrollWidth - el.clientWidth;
      }
    }
    if (past > 1.5) {
      out.tooWide.push(desc(el) + ': its content runs ' + Math.round(past) +
                       ' px past its box: ' + snip(el.textContent, 60));
      reported.push(el);
    } else if (r.right > colRight + 1) {
      out.tooWide.push(desc(el) + ': runs ' + Math.round(r.right - colRight) +
                       ' px past the right edge of its column: ' + snip(el.textContent, 60));
      reported.push(el);
    }
  }

  // (e) a word broken inside a table cell: a run of letters or digits whose characters lie on
  // two lines, with letters or digits on both sides of the break (a break at a space, a hyphen,
  // a dash or a slash is a line break, not a broken word)
  const ALNUM = /[\p{L}\p{N}]/u;
  for (const cell of column.querySelectorAll('td, th')) {
    const w = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
    for (let n = w.nextNode(); n; n = w.nextNode()) {
      const p = n.parentElement;
      if (p && p.closest('mjx-container, script, style')) continue;
      const text = n.nodeValue;
      const pieces = /[^\s\-\u2010-\u2015\/]{2,}/g;
      for (let m = pieces.exec(text); m; m = pieces.exec(text)) {
        const range = document.createRange();
        range.setStart(n, m.index);
        range.setEnd(n, m.index + m[0].length);
        const tops = new Set([...range.getClientRects()].filter(q => q.width > 0).map(q => Math.round(q.top)));
        if (tops.size < 2) continue;
        const charTop = i => { range.setStart(n, m.index + i); range.setEnd(n, m.index + i + 1);
                               const q = range.getBoundingClientRect(); return Math.round(q.top); };
        const first = charTop(0);
        for (let i = 1; i < m[0].length; i++) {
          if (charTop(i) !== first) {
            if (ALNUM.test(m[0][i - 1]) && ALNUM.test(m[0][i]))
              out.brokenWords.push(desc(cell) + ': "' + m[0].slice(0, i) + '|' + m[0].slice(i) + '"');
            break;
          }
        }
      }
    }
  }
  return out;
})
"""


# --------------------------------------------------------------------------- the browser
def find_chromium() -> str | None:
    """The Chromium executable: $CHROMIUM if set, else chromium / chromium-browser on PATH."""
    env = os.environ.get("CHROMIUM")
    if env:
        return shutil.which(env) or (env if os.access(env, os.X_OK) else None)
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Browser:
    """One headless Chromium, launched through Playwright, that checks page after page.  Use as a
    context manager (or call start and close).

    The pages are loaded one after another into one tab of one window of one browser context: a
    context per page would open a window per page (Chromium loads its omnibox WebUI into every
    window, which nearly doubled the CPU time of a run), and a tab per page starts a renderer
    process per page (measured: about 0.5 CPU-seconds a page, a quarter of the book's check).
    Between two pages the tab is emptied to about:blank, which ends the last page's document, its
    timers and its requests, before the next page's listeners are attached, so that each page's
    network log is its own. A tab that timed out or failed (a page stuck in a loop holds its
    renderer) is closed, and the next page gets a new one."""

    def __init__(self, executable: str | None = None, *, startup_timeout: float = 30.0):
        self.executable = executable or find_chromium()
        self.startup_timeout = startup_timeout
        self._playwright = None
        self._browser = None
        self._context = None
        self._tab = None

    def __enter__(self) -> Browser:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Start Playwright's driver, Chromium and its window.  The sandbox stays off, as Chromium
        cannot use it when run as root (which CI does) nor in most containers, and the pages shown
        are this book's own files with the network cut off."""
        if not self.executable or not os.access(self.executable, os.X_OK):
            raise BrowserError(
                f"Chromium not found ({self.executable or 'no chromium on PATH'}): {INSTALL_HINT}")
        self._playwright = sync_playwright().start()
        try:
            self._browser = self._playwright.chromium.launch(
                executable_path=self.executable, args=CHROMIUM_ARGS, chromium_sandbox=False,
                timeout=self.startup_timeout * 1000)
            self._context = self._browser.new_context(viewport=VIEWPORT)
            self._tab = self._new_tab()
        except PlaywrightError as e:
            self.close()
            raise BrowserError(f"Chromium ({self.executable}) did not start ({INSTALL_HINT}): {e.message}") from None

    def close(self) -> None:
        """Shut the browser and Playwright's driver down; idempotent."""
        browser, self._browser, self._context, self._tab = self._browser, None, None, None
        playwright, self._playwright = self._playwright, None
        try:
            if browser is not None:
                browser.close()
        finally:
            if playwright is not None:
                playwright.stop()

    def check_page(self, page: str | os.PathLike, *, root: str | os.PathLike | None = None,
                   timeout: float = DEFAULT_TIMEOUT, js_errors: bool = False) -> list[str]:
        """Problems of one HTML file, each 'NAME: kind: detail' (NAME relative to root).
        With js_errors, uncaught JavaScript exceptions are problems too.  Raises BrowserError
        if the browser is gone."""
        page = Path(page).resolve()
        root = Path(root).resolve() if root is not None else page.parent
        name = _rel(page, root)
        if self._context is None or not self._browser.is_connected():
            raise BrowserError("browser is not running")
        reusable = False
        try:
            if self._tab is None or self._tab.is_closed():
                self._tab = self._new_tab()
            problems = _check(self._tab, page.as_uri(), name, root, timeout, js_errors)
            # a page that timed out may still hold its renderer: its tab is not reused
            reusable = not any(f"{name}: timeout: " in line for line in problems)
            return problems
        except PlaywrightError as e:
            message = e.message.strip().partition("\n")[0]  # not Playwright's call log after it
            if not self._browser.is_connected():
                raise BrowserError(f"browser exited: {message}") from None
            return [f"{name}: browser error: {message}"]
        finally:
            self._empty_tab(reusable)

    def _new_tab(self) -> Page:
        tab = self._context.new_page()
        tab.add_init_script(STAY_JS)
        return tab

    def _empty_tab(self, reusable: bool) -> None:
        """End the checked page's document (about:blank), or close its tab if it cannot be reused
        or does not empty within a few seconds; the next page then gets a new tab."""
        tab = self._tab
        if tab is None or not self._browser.is_connected():
            return
        if reusable:
            try:
                tab.goto("about:blank", wait_until="load", timeout=5000)
                return
            except PlaywrightError:
                pass
        self._tab = None
        try:
            tab.close()
        except PlaywrightError:
            pass


class _Traffic:
    """The requests and uncaught exceptions of one tab, from Playwright's events.  Chromium reports
    a request's failure to Playwright before the page learns of it, so by the time the in-page
    checks return, every failure they could have seen is recorded here."""

    def __init__(self, tab: Page):
        self.remote: dict[str, str] = {}  # url -> resource type, in the order first requested
        self.failed: list[tuple[str, str, str]] = []  # (url, resource type, error text)
        self.page_errors: list[PlaywrightError] = []
        # (Playwright tags each handler with an attribute, so no bound builtins like list.append.)
        self._tab = tab
        self._handlers = {"request": self._on_request, "requestfailed": self._on_failed,
                          "websocket": lambda ws: self.remote.setdefault(ws.url, "websocket"),
                          "pageerror": lambda error: self.page_errors.append(error)}
        for event, handler in self._handlers.items():
            tab.on(event, handler)

    def detach(self) -> None:
        """Stop listening: the tab goes on to other pages."""
        for event, handler in self._handlers.items():
            self._tab.remove_listener(event, handler)

    def _on_request(self, request: Request) -> None:
        if _is_remote(request.url):
            self.remote.setdefault(request.url, request.resource_type)

    def _on_failed(self, request: Request) -> None:
        self.failed.append((request.url, request.resource_type, request.failure or "failed"))


def _check(tab: Page, url: str, name: str, root: Path, timeout: float, js_errors: bool) -> list[str]:
    """Load url in the tab (empty, with STAY_JS as its init script), wait for MathJax, inspect the
    page and its traffic."""
    traffic = _Traffic(tab)
    try:
        return _load_and_inspect(tab, url, name, root, timeout, js_errors, traffic)
    finally:
        traffic.detach()


def _load_and_inspect(tab: Page, url: str, name: str, root: Path, timeout: float, js_errors: bool,
                      traffic: _Traffic) -> list[str]:
    try:
        tab.goto(url, wait_until="load", timeout=timeout * 1000)
    except PlaywrightTimeoutError:
        return [f"{name}: timeout: page did not finish loading within {timeout:g} s"]
    except PlaywrightError as e:
        failure = re.search(r"net::ERR_[A-Z_]+", e.message)
        if failure is None:
            raise
        return [f"{name}: load failed: {failure.group()}"]
    limit = timeout + ANSWER_GRACE
    try:
        state = _run(tab, WAIT_MATHJAX_JS, int(timeout * 1000), limit)
        found = _run(tab, INSPECT_JS, int(min(timeout, 5.0) * 1000), limit)
    except PlaywrightTimeoutError:
        return [f"{name}: timeout: page stopped answering (an in-page check took over {limit:g} s)"]
    problems = []
    if state == "timeout":
        problems.append(f"{name}: timeout: MathJax did not finish typesetting within {timeout:g} s")
    elif state.startswith("error"):
        problems.append(f"{name}: MathJax error: typesetting failed: {state[6:].strip()}")
    return problems + _problems(name, root, found, traffic, mathjax_state=state, js_errors=js_errors)


def _run(tab: Page, function: str, arg: object, limit: float) -> object:
    """The JSON value an async in-page function resolves to.  page.evaluate would wait forever
    for a page stuck in a loop; wait_for_function gives up after `limit` seconds (raising
    PlaywrightTimeoutError), and as the promise the function returns is truthy, it calls the
    function once and yields what the promise resolves to."""
    return tab.wait_for_function(function, arg=arg, timeout=limit * 1000).json_value()


def _is_remote(url: str) -> bool:
    return urllib.parse.urlsplit(url).scheme.lower() not in LOCAL_SCHEMES


def _rel(path: Path, root: Path) -> str:
    try:
        return path.relative_to(root).as_posix()
    except ValueError:
        return str(path)


def _show_url(url: str, root: Path) -> str:
    if url.startswith("file:"):
        return _rel(Path(urllib.request.url2pathname(urllib.parse.urlparse(url).path)), root)
    return url


# The innermost frame of a V8 stack trace: "    at f (URL:LINE:COL)" or "    at URL:LINE:COL".
_STACK_FRAME = re.compile(r"^\s*at (?:.*\()?(\S+?):(\d+):\d+\)?$", re.MULTILINE)


def _js_error(error: PlaywrightError, root: Path) -> str:
    """'Name: message (file:line)'; without the location when the error has no stack (a syntax
    error of a whole script, a thrown non-Error)."""
    text = f"{error.name}: {error.message}" if error.name else error.message
    line = text.splitlines()[0] if text.strip() else "?"
    frame = _STACK_FRAME.search(error.stack or "")
    return f"{line} ({_show_url(frame[1], root)}:{frame[2]})" if frame else line


def _problems(name: str, root: Path, found: dict, traffic: _Traffic, *, mathjax_state,
              js_errors: bool = False) -> list[str]:
    out: list[str] = []
    for item in found.get("rawMath", []):
        hint = " (MathJax did not load)" if mathjax_state in ("absent", "not-loaded") else ""
        out.append(f"{name}: raw TeX: math not typeset{hint}: {item}")
    for item in found.get("mathErrors", []):
        out.append(f"{name}: MathJax error: {item}")
    for item in found.get("texText", []):
        out.append(f"{name}: raw TeX in text: {item}")

    remote = dict(traffic.remote)
    for url in found.get("blockedNavigations", []):
        if _is_remote(url):
            remote.setdefault(url, "navigation")
    for url, kind in remote.items():
        out.append(f"{name}: remote request: {url} ({kind})")
    missing: dict[str, str] = {}
    for url, kind, why in traffic.failed:
        # Remote ones are reported above; ERR_ABORTED is a request the page cancelled, not one
        # that failed.
        if url in remote or why == "net::ERR_ABORTED":
            continue
        if kind == "image":
            missing.setdefault(url, why)
        else:
            out.append(f"{name}: failed resource: {_show_url(url, root)} ({kind}, {why})")
    for img in found.get("images", []):
        if img["url"] not in remote:
            missing.setdefault(img["url"], img["why"])
    for img_url, why in missing.items():
        out.append(f"{name}: missing image: {_show_url(img_url, root) or '<img> without src'} ({why})")

    for item in found.get("errorOutputs", []):
        out.append(f"{name}: error output: {item}")
    if found.get("tracebacks", 0) > found.get("tracebacksInOutputs", 0):
        out.append(f"{name}: traceback in text: {found.get('tracebackSnippet', '')}")
    for item in found.get("tooWide", []):
        out.append(f"{name}: wider than its column: {item}")
    for item in found.get("brokenWords", []):
        out.append(f"{name}: broken word in a table cell: {item}")
    if js_errors:
        for error in traffic.page_errors:
            out.append(f"{name}: JavaScript error: {_js_error(error, root)}")
    return _capped(out)


def _capped(lines: list[str], limit: int = MAX_PER_KIND) -> list[str]:
    """At most `limit` lines of each kind (a page whose MathJax is broken has hundreds)."""
    kept: list[str] = []
    seen: dict[tuple[str, str], int] = {}
    for line in lines:
        page, kind = line.split(": ", 2)[:2]
        seen[page, kind] = seen.get((page, kind), 0) + 1
        if seen[page, kind] <= limit:
            kept.append(line)
    for (page, kind), n in seen.items():
        if n > limit:
            kept.append(f"{page}: {kind}: ... and {n - limit} more")
    return kept


# --------------------------------------------------------------------------- whole books
def find_pages(html_dir: str | os.PathLike) -> list[Path]:
    """Every *.html under html_dir, except inside _static/_sources/_images folders."""
    root = Path(html_dir)
    return sorted(p for p in root.rglob("*.html")
                  if p.is_file() and not SKIP_DIRS.intersection(p.relative_to(root).parts[:-1]))


def check_page(browser: Browser, page: str | os.PathLike, *, root=None,
               timeout: float = DEFAULT_TIMEOUT, js_errors: bool = False) -> list[str]:
    """Problems of one page, using a running Browser."""
    return browser.check_page(page, root=root, timeout=timeout, js_errors=js_errors)


def check_pages(html_dir: str | os.PathLike, *, timeout: float = DEFAULT_TIMEOUT,
                executable: str | None = None, js_errors: bool = False) -> list[str]:
    """Problems of every page under html_dir (one browser for all); [] means all is well."""
    root = Path(html_dir)
    if not root.is_dir():
        return [f"{html_dir}: not a directory (build the book first: make book)"]
    pages = find_pages(root)
    if not pages:
        return [f"{html_dir}: no .html files found"]
    problems: list[str] = []
    try:
        with Browser(executable) as browser:
            for page in pages:
                try:
                    problems += browser.check_page(page, root=root, timeout=timeout,
                                                   js_errors=js_errors)
                except BrowserError as e:  # the browser died: nothing more can be checked
                    problems.append(f"{_rel(page.resolve(), root.resolve())}: browser error: {e}")
                    break
    except BrowserError as e:
        problems.append(f"browser: {e}")
    return problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("html_dir", help="the built HTML book, e.g. book/_build/html")
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT,
                    help="seconds to wait for each page's load and, separately, for MathJax (default %(default)s)")
    ap.add_argument("--chromium", default=None, help="Chromium executable (default: $CHROMIUM or chromium on PATH)")
    ap.add_argument("--js-errors", action="store_true",
                    help="also report uncaught JavaScript exceptions")
    args = ap.parse_args(argv)
    start = time.monotonic()
    n = len(find_pages(args.html_dir)) if Path(args.html_dir).is_dir() else 0
    problems = check_pages(args.html_dir, timeout=args.timeout, executable=args.chromium,
                           js_errors=args.js_errors)
    for line in problems:
        print(line)
    took = time.monotonic() - start
    if problems:
        print(f"{len(problems)} problem(s) on {n} pages checked ({took:.1f} s)", file=sys.stderr)
        return 1
    print(f"{n} pages checked, no problems")
    return 0


if __name__ == "__main__":
    sys.exit(main())
