"""Open every page of the built HTML book in headless Chromium and report what a reader would see
go wrong: math left as raw TeX, missing images, error output or tracebacks, remote requests.

    python tests/browser_check.py book/_build/html

prints one line per problem and exits 1, or prints "N pages checked, no problems" and exits 0.

Only the standard library is used.  Chromium is driven through the DevTools protocol over
``--remote-debugging-pipe``: the browser reads NUL-terminated JSON commands from its fd 3 and
writes NUL-terminated JSON replies and events to its fd 4.  One browser serves all pages; every
page gets a fresh target (tab), so its network log is its own.  All name resolution is mapped to
NOTFOUND, so a page that reaches for the network is reported and never actually reaches it.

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
* timeout: the page did not load, or MathJax did not finish, within the timeout.

With --js-errors (js_errors=True) uncaught JavaScript exceptions are problems too; they are not by
default, since every page of a Jupyter Book 1.x build currently declares THEBE_JS_URL twice.
The page checked stays the file asked for: a later navigation of the main frame (Sphinx's
index.html is a meta refresh) is blocked, the page it leads to is checked on its own.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

DEFAULT_TIMEOUT = 20.0  # seconds, for loading a page and, separately, for MathJax
MAX_PER_KIND = 10  # problem lines of one kind per page; the rest are counted
SKIP_DIRS = frozenset({"_static", "_sources", "_images"})
LOCAL_SCHEMES = frozenset({"file", "data", "blob", "about", "chrome", "devtools"})
INSTALL_HINT = (
    "install Debian's chromium package (as root: apt-get update && "
    "apt-get install -y --no-install-recommends chromium; or run .ci/ensure-chromium)"
)
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--disable-background-timer-throttling",
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
    "--mute-audio",
    "--window-size=1280,1024",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--remote-debugging-pipe",
]


class BrowserError(RuntimeError):
    """Chromium could not be started, died, or stopped answering."""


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

# Inspects the typeset DOM; returns a JSON-able dict of findings.
INSPECT_JS = r"""
(async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const snip = (s, n = 100) => (s || '').replace(/\s+/g, ' ').trim().slice(0, n);
  const desc = el => el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
    [...el.classList].slice(0, 3).map(c => '.' + c).join('');
  const out = {rawMath: [], mathErrors: [], texText: [], images: [], errorOutputs: [],
               tracebacks: 0, tracebacksInOutputs: 0, tracebackSnippet: ''};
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
    sleep(5000),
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
  return out;
})()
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
    """A headless Chromium driven over --remote-debugging-pipe.  Use as a context manager."""

    def __init__(self, executable: str | None = None, *, startup_timeout: float = 30.0):
        self.executable = executable or find_chromium()
        self.startup_timeout = startup_timeout
        self.proc: subprocess.Popen | None = None
        self._wfd = self._rfd = None
        self._buf = b""
        self._next_id = 0
        self._events: dict[str | None, list[dict]] = {}
        # per session: {"frame": main frame id, "loaded": bool, "blocked": [network ids]}
        self._nav: dict[str, dict] = {}
        self._profile: tempfile.TemporaryDirectory | None = None
        self._stderr = None
        self.version = ""

    # -- lifecycle
    def __enter__(self) -> "Browser":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        if not self.executable or not os.access(self.executable, os.X_OK):
            raise BrowserError(
                f"Chromium not found ({self.executable or 'no chromium on PATH'}): {INSTALL_HINT}")
        to_chrome_r, to_chrome_w = os.pipe()
        from_chrome_r, from_chrome_w = os.pipe()

        def child_fds() -> None:  # runs in the child between fork and exec
            # Move both ends out of the way first (a plain dup2(fd, fd) would keep CLOEXEC).
            r = fcntl.fcntl(to_chrome_r, fcntl.F_DUPFD_CLOEXEC, 10)
            w = fcntl.fcntl(from_chrome_w, fcntl.F_DUPFD_CLOEXEC, 10)
            os.dup2(r, 3)  # inheritable: survives exec
            os.dup2(w, 4)

        try:
            self._profile = tempfile.TemporaryDirectory(prefix="browser-check-",
                                                        ignore_cleanup_errors=True)
            self._stderr = tempfile.TemporaryFile()
            args = [self.executable, *CHROMIUM_FLAGS,
                    f"--user-data-dir={self._profile.name}", "about:blank"]
            try:
                self.proc = subprocess.Popen(
                    args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                    stderr=self._stderr, close_fds=False, preexec_fn=child_fds,
                    start_new_session=True)
            except OSError as e:
                raise BrowserError(f"cannot start Chromium {self.executable}: {e}; {INSTALL_HINT}") from e
        except BaseException:
            for fd in (to_chrome_r, to_chrome_w, from_chrome_r, from_chrome_w):
                os.close(fd)
            self.close()
            raise
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._wfd, self._rfd = to_chrome_w, from_chrome_r
        try:
            self.version = self.call("Browser.getVersion", timeout=self.startup_timeout).get("product", "")
        except BrowserError as e:
            tail = self._stderr_tail()
            self.close()
            detail = f"{e}" + (f"\n{tail}" if tail and tail not in str(e) else "")
            raise BrowserError(f"Chromium ({self.executable}) did not start ({INSTALL_HINT}): {detail}") from None

    def close(self) -> None:
        """Shut the browser down (politely, then by killing its process group); idempotent."""
        proc, self.proc = self.proc, None
        if proc is not None:
            if proc.returncode is None and self._wfd is not None and not _has_exited(proc.pid):
                try:
                    self._send("Browser.close", {})
                except (BrowserError, OSError):
                    pass
                _wait_exit_unreaped(proc.pid, 5.0)
            # Then its whole process group (zygote, renderers, ...: it was started as the leader
            # of a new session).  The leader is not reaped yet, so its pid, which is the group
            # id, cannot have been reused.  (crashpad daemonizes; it exits with the browser.)
            if proc.returncode is None:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for name in ("_wfd", "_rfd"):
            fd = getattr(self, name)
            if fd is not None:
                setattr(self, name, None)
                try:
                    os.close(fd)
                except OSError:
                    pass
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        if self._profile is not None:
            self._profile.cleanup()
            self._profile = None

    def _stderr_tail(self, n: int = 800) -> str:
        if self._stderr is None:
            return ""
        try:
            self._stderr.seek(0)
            text = self._stderr.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""
        text = "\n".join(l for l in text.splitlines() if l.strip())
        return text[-n:]

    # -- protocol
    def _send(self, method: str, params: dict | None, session: str | None = None) -> int:
        if self._wfd is None:
            raise BrowserError("browser is not running")
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        data = json.dumps(msg).encode() + b"\0"
        # Commands are small; the pipe buffer takes them whole unless the browser has hung.
        _, ready, _ = select.select([], [self._wfd], [], 10)
        if not ready:
            raise BrowserError(f"browser does not read commands ({method})")
        while data:
            try:
                n = os.write(self._wfd, data)
            except (BrokenPipeError, OSError) as e:
                raise BrowserError(f"browser pipe closed ({e})") from None
            data = data[n:]
        return self._next_id

    def _read_message(self, deadline: float) -> dict | None:
        """The next message, or None once the deadline has passed."""
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self._rfd], [], [], left)
            if not ready:
                return None
            chunk = os.read(self._rfd, 1 << 20)
            if not chunk:
                code = self.proc.poll() if self.proc else None
                tail = self._stderr_tail()
                raise BrowserError(f"browser exited (code {code})" + (f": {tail}" if tail else ""))
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def _dispatch_until(self, deadline: float, done) -> dict | None:
        """Read messages (storing events) until done(msg) is true; None on timeout."""
        while True:
            msg = self._read_message(deadline)
            if msg is None:
                return None
            if "method" in msg and "id" not in msg:
                bucket = self._events.get(msg.get("sessionId"))  # pages being checked only
                if bucket is not None:
                    bucket.append(msg)
                if msg["method"] == "Fetch.requestPaused":
                    self._on_document_request(msg)
            if done(msg):
                return msg

    def _on_document_request(self, msg: dict) -> None:
        """Let a page's own document (and its iframes) load, but keep the page where it is:
        a later main-frame navigation (a meta refresh like Sphinx's index.html, a script
        setting location) is failed, so the document checked is the file asked for."""
        session, p = msg.get("sessionId"), msg.get("params", {})
        nav = self._nav.get(session)
        if nav is not None and p.get("frameId") == nav["frame"]:
            if nav["loaded"]:
                nav["blocked"].append(p.get("networkId"))
                self._send("Fetch.failRequest", {"requestId": p["requestId"],
                                                 "errorReason": "BlockedByClient"}, session)
                return
            nav["loaded"] = True
        self._send("Fetch.continueRequest", {"requestId": p["requestId"]}, session)

    def call(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 30.0) -> dict:
        """Send a command and return its result (raises BrowserError on error or timeout)."""
        mid = self._send(method, params, session)
        msg = self._dispatch_until(time.monotonic() + timeout, lambda m: m.get("id") == mid)
        if msg is None:
            raise BrowserError(f"no answer to {method} within {timeout:g} s")
        if "error" in msg:
            raise BrowserError(f"{method}: {msg['error'].get('message')} {msg['error'].get('data', '')}".strip())
        return msg.get("result", {})

    def wait_event(self, session: str, method: str, timeout: float, match=lambda params: True) -> dict | None:
        """Wait for an event of a session whose params satisfy match (already received ones
        count); None on timeout."""
        def wanted(m):
            return (m.get("sessionId") == session and m.get("method") == method
                    and "id" not in m and match(m.get("params", {})))
        for ev in self._events.get(session, []):
            if wanted(ev):
                return ev
        return self._dispatch_until(time.monotonic() + timeout, wanted)

    def drain(self, quiet: float = 0.2) -> None:
        """Take in whatever events are still in flight (until `quiet` seconds pass without one)."""
        while self._dispatch_until(time.monotonic() + quiet, lambda m: True) is not None:
            pass

    def evaluate(self, session: str, expression: str, timeout: float) -> object:
        res = self.call("Runtime.evaluate", {
            "expression": expression, "awaitPromise": True, "returnByValue": True,
            "timeout": int(timeout * 1000),
        }, session, timeout=timeout + 10)
        if "exceptionDetails" in res:
            d = res["exceptionDetails"]
            text = (d.get("exception") or {}).get("description") or d.get("text")
            raise BrowserError(f"in-page script failed: {text}")
        return res.get("result", {}).get("value")

    # -- pages
    def check_page(self, page: str | os.PathLike, *, root: str | os.PathLike | None = None,
                   timeout: float = DEFAULT_TIMEOUT, js_errors: bool = False) -> list[str]:
        """Problems of one HTML file, each 'NAME: kind: detail' (NAME relative to root).
        With js_errors, uncaught JavaScript exceptions are problems too."""
        page = Path(page).resolve()
        root = Path(root).resolve() if root is not None else page.parent
        name = _rel(page, root)
        url = page.as_uri()
        problems: list[str] = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = None
        try:
            session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            self._events[session] = []
            self._nav[session] = {"frame": target, "loaded": False, "blocked": []}
            for domain in ("Network", "Page", "Runtime"):
                self.call(f"{domain}.enable", {}, session)
            self.call("Page.setLifecycleEventsEnabled", {"enabled": True}, session)
            self.call("Fetch.enable", {"patterns": [{"urlPattern": "*", "resourceType": "Document",
                                                     "requestStage": "Request"}]}, session)
            nav = self.call("Page.navigate", {"url": url}, session, timeout=timeout)
            if nav.get("errorText"):
                return [f"{name}: load failed: {nav['errorText']}"]
            loader = nav.get("loaderId")
            # The load event of this very navigation (not a late one of the initial about:blank).
            if self.wait_event(session, "Page.lifecycleEvent", timeout, lambda p: (
                    p.get("name") == "load" and p.get("frameId") == target
                    and (loader is None or p.get("loaderId") == loader))) is None:
                problems.append(f"{name}: timeout: page did not finish loading within {timeout:g} s")
            else:
                state = self.evaluate(session, f"({WAIT_MATHJAX_JS})({int(timeout * 1000)})", timeout)
                if state == "timeout":
                    problems.append(f"{name}: timeout: MathJax did not finish typesetting within {timeout:g} s")
                elif isinstance(state, str) and state.startswith("error"):
                    problems.append(f"{name}: MathJax error: typesetting failed: {state[6:].strip()}")
                found = self.evaluate(session, INSPECT_JS, timeout) or {}
                self.drain()
                problems += _problems(name, root, found, self._events.get(session, []),
                                      mathjax_state=state, js_errors=js_errors,
                                      blocked=self._nav[session]["blocked"])
        except BrowserError as e:
            problems.append(f"{name}: browser error: {e}")
            if self.proc is None or self.proc.poll() is not None:
                raise
        finally:
            if self.proc is not None and self.proc.poll() is None:
                try:
                    self.call("Target.closeTarget", {"targetId": target}, timeout=10)
                except BrowserError:
                    pass
            self._events.pop(session, None)
            self._nav.pop(session, None)
        return problems


def _has_exited(pid: int) -> bool:
    """Whether child pid has exited, without reaping it (its pid stays reserved)."""
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOWAIT | os.WNOHANG) is not None
    except ChildProcessError:
        return True


def _wait_exit_unreaped(pid: int, timeout: float) -> None:
    """Wait until child pid has exited, leaving it unreaped."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not _has_exited(pid):
        time.sleep(0.02)


def _rel(path: Path, root: Path) -> str:
    try:
        return path.relative_to(root).as_posix()
    except ValueError:
        return str(path)


def _show_url(url: str, root: Path) -> str:
    if url.startswith("file:"):
        return _rel(Path(urllib.request.url2pathname(urllib.parse.urlparse(url).path)), root)
    return url


def _problems(name: str, root: Path, found: dict, events: list[dict], *, mathjax_state,
              js_errors: bool = False, blocked=()) -> list[str]:
    out: list[str] = []
    for item in found.get("rawMath", []):
        hint = " (MathJax did not load)" if mathjax_state in ("absent", "not-loaded") else ""
        out.append(f"{name}: raw TeX: math not typeset{hint}: {item}")
    for item in found.get("mathErrors", []):
        out.append(f"{name}: MathJax error: {item}")
    for item in found.get("texText", []):
        out.append(f"{name}: raw TeX in text: {item}")

    requests: dict[str, dict] = {}
    remote: list[str] = []
    for ev in events:
        method, p = ev.get("method"), ev.get("params", {})
        if method == "Network.requestWillBeSent":
            req_url = p.get("request", {}).get("url", "")
            requests[p.get("requestId")] = {"url": req_url, "type": p.get("type", "")}
            scheme = urllib.parse.urlsplit(req_url).scheme.lower()
            if scheme not in LOCAL_SCHEMES and req_url not in remote:
                remote.append(req_url)
                out.append(f"{name}: remote request: {req_url} ({p.get('type', '?')})")
        elif method == "Network.webSocketCreated":
            out.append(f"{name}: remote request: {p.get('url', '')} (WebSocket)")
    missing: dict[str, str] = {}
    for ev in events:
        if ev.get("method") != "Network.loadingFailed":
            continue
        p = ev.get("params", {})
        req = requests.get(p.get("requestId"), {})
        req_url, kind = req.get("url", "?"), p.get("type") or req.get("type", "")
        if req_url in remote or p.get("canceled") or p.get("requestId") in blocked:
            continue
        why = p.get("errorText") or p.get("blockedReason") or "failed"
        if kind == "Image":
            missing.setdefault(req_url, why)
        else:
            out.append(f"{name}: failed resource: {_show_url(req_url, root)} ({kind or '?'}, {why})")
    for img in found.get("images", []):
        if img["url"] in remote:
            continue
        missing.setdefault(img["url"], img["why"])
    for img_url, why in missing.items():
        out.append(f"{name}: missing image: {_show_url(img_url, root) or '<img> without src'} ({why})")

    for item in found.get("errorOutputs", []):
        out.append(f"{name}: error output: {item}")
    if found.get("tracebacks", 0) > found.get("tracebacksInOutputs", 0):
        out.append(f"{name}: traceback in text: {found.get('tracebackSnippet', '')}")
    if js_errors:
        for ev in events:
            if ev.get("method") == "Runtime.exceptionThrown":
                d = ev.get("params", {}).get("exceptionDetails", {})
                text = (d.get("exception") or {}).get("description") or d.get("text", "")
                where = _show_url(d.get("url", ""), root)
                out.append(f"{name}: JavaScript error: {text.splitlines()[0] if text else '?'}"
                           f" ({where}:{d.get('lineNumber', 0) + 1})")
    return _capped(out)


def _capped(lines: list[str], limit: int = MAX_PER_KIND) -> list[str]:
    """At most `limit` lines of each kind (a page whose MathJax is broken has hundreds)."""
    kept: list[str] = []
    seen: dict[str, int] = {}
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
