"""The browser check (tests/browser_check.py) can fail: synthetic pages with one defect each are
reported with the right kind of message, and clean pages (including typeset MathJax) are not.

Needs Debian's chromium (CI: .ci/ensure-chromium), which the check drives through Playwright
(pinned in environment.txt).  Without chromium these tests fail, on purpose.
"""

import http.server
import importlib.util
import shutil
import struct
import subprocess
import sys
import threading
import zlib
from pathlib import Path

import pytest

import browser_check as bc

SCRIPT = Path(__file__).with_name("browser_check.py")

# MathJax configuration exactly as Sphinx/myst writes it into the book's pages.
MATHJAX_HEAD = ('<script>window.MathJax = {"options": {"processHtmlClass": '
                '"tex2jax_process|mathjax_process|math|output_area"}}</script>\n'
                '<script defer="defer" src="mathjax/tex-chtml.js"></script>')

# myst-nb 1.x markup of a cell with a stderr and an error output (from a sphinx build).
MYSTNB_STDERR = """
<div class="cell docutils container"><div class="cell_output docutils container">
<div class="output stderr highlight-myst-ansi notranslate"><div class="highlight"><pre><span></span>UserWarning: something is off
</pre></div></div></div></div>"""
MYSTNB_TRACEBACK = """
<div class="cell docutils container"><div class="cell_output docutils container">
<div class="output traceback highlight-ipythontb notranslate"><div class="highlight"><pre><span></span><span class="gt">---------------------------------------------------------------------------</span>
<span class="ne">ZeroDivisionError</span>                         Traceback (most recent call last)
<span class="n">Cell</span> <span class="n">In</span><span class="p">[</span><span class="mi">1</span><span class="p">],</span> line 1
<span class="ne">----&gt; </span><span class="mi">1</span> 1/0
<span class="ne">ZeroDivisionError</span>: division by zero
</pre></div></div></div></div>"""

# A docutils system message as Sphinx renders one left in the document.
DOCUTILS_MESSAGE = """
<aside class="system-message"><p class="system-message-title">System Message: ERROR/3
(<span class="docutils literal">intro.md</span>, line 7)</p>
<p>Unknown directive type "fancy".</p></aside>"""


def tiny_png() -> bytes:
    """A valid 1x1 RGB PNG."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00\x20\x40\x60"))
            + chunk(b"IEND", b""))


def write_page(folder: Path, name: str, body: str, head: str = "") -> Path:
    page = folder / name
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(f'<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>{name}</title>\n'
                    f"{head}\n</head><body>\n{body}\n</body></html>\n", encoding="utf-8")
    return page


@pytest.fixture(scope="module")
def browser():
    try:
        b = bc.Browser()
        b.start()
    except bc.BrowserError as e:
        pytest.fail(f"the browser check needs Chromium: {e}", pytrace=False)
    try:
        yield b
    finally:
        b.close()


@pytest.fixture(scope="module")
def mathjax_dir(tmp_path_factory):
    """A folder holding a copy of the MathJax 3 that sphinx-mathjax-offline ships."""
    spec = importlib.util.find_spec("sphinx-mathjax-offline")  # installs under this hyphenated name
    assert spec is not None and spec.origin, "sphinx-mathjax-offline is not installed"
    source = Path(spec.origin).parent / "static" / "mathjax"
    assert (source / "tex-chtml.js").is_file(), source
    folder = tmp_path_factory.mktemp("mathjax-site")
    shutil.copytree(source, folder / "mathjax")
    return folder


def check(browser, page, **kwargs):
    return bc.check_page(browser, page, root=page.parent, **{"timeout": 15, **kwargs})


def only(problems, kind):
    """The problems must be exactly one, of the given kind; return its detail."""
    assert len(problems) == 1, problems
    assert f": {kind}: " in problems[0], problems
    return problems[0]


# ------------------------------------------------------------------ each defect is reported
def test_raw_math_span(browser, tmp_path):
    page = write_page(tmp_path, "p.html", r'<p>A square <span class="math notranslate nohighlight">\(x^2\)</span>.</p>')
    line = only(check(browser, page), "raw TeX")
    assert line.startswith("p.html: ") and "span.math" in line and r"\(x^2\)" in line


@pytest.mark.parametrize("body, tex", [
    (r"<p>dollarmath was off: $$E = m c^2$$</p>", r"$$E = m c^2$$"),
    (r"<details><summary>Proof</summary><p>\begin{align} a \end{align}</p></details>", r"\begin{align}"),
    (r'<div style="display: none"><p>hidden \[y\]</p></div>', r"\[y\]"),
])
def test_raw_tex_in_text(browser, tmp_path, body, tex):
    # Collapsed and hidden content counts: a reader can open it.
    page = write_page(tmp_path, "p.html", body)
    assert tex in only(check(browser, page), "raw TeX in text")


@pytest.mark.parametrize("body, detail", [
    ('<p><img src="missing.png" alt="a plot"></p>', "missing.png (net::ERR_FILE_NOT_FOUND)"),
    ('<p><img src="broken.png" alt="not an image"></p>', "broken.png (naturalWidth is 0)"),
    # far below the fold, so the browser would not load it by itself
    ('<p style="margin-top: 5000px"><img loading="lazy" src="lazy.png"></p>', "lazy.png (net::ERR_FILE_NOT_FOUND)"),
    ('<p><img alt="no source"></p>', "<img> without src (no src)"),
])
def test_missing_image(browser, tmp_path, body, detail):
    (tmp_path / "broken.png").write_bytes(b"this is no PNG")
    page = write_page(tmp_path, "p.html", body)
    assert only(check(browser, page), "missing image").endswith(f": missing image: {detail}")


@pytest.mark.parametrize("body, text", [
    (MYSTNB_STDERR, "UserWarning: something is off"),
    (MYSTNB_TRACEBACK, "ZeroDivisionError"),
    (DOCUTILS_MESSAGE, "System Message: ERROR/3"),
])
def test_mystnb_error_outputs(browser, tmp_path, body, text):
    page = write_page(tmp_path, "p.html", body)
    line = only(check(browser, page), "error output")  # the traceback text inside is not a second problem
    assert text in line


def test_traceback_text(browser, tmp_path):
    page = write_page(tmp_path, "p.html", "<pre>Traceback (most recent call last):\n"
                                          '  File "x.py", line 1\nValueError: bad</pre>')
    assert "Traceback (most recent call last)" in only(check(browser, page), "traceback in text")


@pytest.mark.parametrize("head, body, line", [
    ('<script src="https://example.com/x.js"></script>', "<p>hi</p>", "https://example.com/x.js (script)"),
    ("", '<img src="http://example.org/plot.png">', "http://example.org/plot.png (image)"),
    ('<link rel="stylesheet" href="https://fonts.example.net/a.css">', "<p>hi</p>",
     "https://fonts.example.net/a.css (stylesheet)"),
    ("", '<iframe src="https://www.youtube.com/embed/x"></iframe>', "https://www.youtube.com/embed/x (document)"),
    ("", '<script>fetch("https://api.example.com/data").catch(() => {})</script>', "https://api.example.com/data (fetch)"),
    ("", '<script>new WebSocket("wss://live.example.com/feed")</script>', "wss://live.example.com/feed (websocket)"),
    ('<meta http-equiv="Refresh" content="0; url=https://example.com/moved">', "<p>moved</p>",
     "https://example.com/moved (navigation)"),
])
def test_remote_request(browser, tmp_path, head, body, line):
    page = write_page(tmp_path, "p.html", body, head)
    assert only(check(browser, page), "remote request").endswith(f": remote request: {line}")


@pytest.fixture
def http_server():
    """A web server on 127.0.0.1: its port, and the list of paths requested from it."""
    hits = []

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            hits.append(self.path)
            self.send_response(204)
            self.end_headers()

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.server_address[1], hits
    finally:
        server.shutdown()
        thread.join()
        server.server_close()


def test_remote_requests_never_reach_the_network(browser, tmp_path, http_server):
    # A server that is reachable, by IP address and by name: the page's requests are reported and
    # none arrives.
    port, hits = http_server
    urls = [f"http://127.0.0.1:{port}/plot.png", f"http://localhost:{port}/x.js",
            f"http://127.0.0.1:{port}/data", f"ws://127.0.0.1:{port}/feed"]
    page = write_page(tmp_path, "p.html", "\n".join([
        f'<img src="{urls[0]}">', f'<script src="{urls[1]}"></script>',
        f'<script>fetch("{urls[2]}").catch(() => {{}}); new WebSocket("{urls[3]}");</script>',
    ]))
    problems = check(browser, page)
    assert sorted(p.split(": remote request: ")[1].split(" ")[0] for p in problems) == sorted(urls), problems
    assert hits == []


def test_failed_resource(browser, tmp_path):
    page = write_page(tmp_path, "p.html", "<p>hi</p>", '<link rel="stylesheet" href="_static/gone.css">')
    assert only(check(browser, page), "failed resource").endswith(
        ": failed resource: _static/gone.css (stylesheet, net::ERR_FILE_NOT_FOUND)")


@pytest.mark.parametrize("tex, message", [
    (r"\frac{1}", r"Missing argument for \frac"),  # a TeX error: MathJax writes an merror node
    (r"\undefinedmacro x", r"undefined control sequence \undefinedmacro"),  # shown in red, no merror
])
def test_mathjax_error(browser, mathjax_dir, tex, message):
    page = write_page(mathjax_dir, "bad-tex.html",
                      rf'<p><span class="math notranslate nohighlight">\({tex}\)</span></p>', MATHJAX_HEAD)
    assert message in only(check(browser, page), "MathJax error")


def test_mathjax_script_missing(browser, tmp_path):
    # No 20 s wait: MathJax is reported missing, and the math it should have typeset as raw.
    page = write_page(tmp_path, "p.html", r'<div class="math notranslate nohighlight">\[x\]</div>', MATHJAX_HEAD)
    problems = check(browser, page)
    assert len(problems) == 2, problems
    assert any(": failed resource: mathjax/tex-chtml.js" in p for p in problems), problems
    assert any(": raw TeX: math not typeset (MathJax did not load)" in p for p in problems), problems


@pytest.mark.parametrize("promise, message", [
    ("new Promise(() => {})", "timeout: MathJax did not finish typesetting within 2 s"),
    ("Promise.reject(new Error('no TeX input jax'))", "MathJax error: typesetting failed: no TeX input jax"),
])
def test_mathjax_startup_fails(browser, tmp_path, promise, message):
    # A stand-in for MathJax whose startup never ends, or fails.
    page = write_page(tmp_path, "p.html", "<p>no math</p>",
                      f"<script>window.MathJax = {{startup: {{promise: {promise}}}}};</script>")
    [problem] = bc.check_page(browser, page, root=tmp_path, timeout=2)
    assert problem == f"p.html: {message}"


def test_page_that_stops_answering(browser, tmp_path, monkeypatch):
    # The page spins a renderer's core until the check gives up, after the time limit plus the grace:
    # the grace cut from 2 s to 0.5 s (what it is does not matter here), so it spins for 1.5 s, not 3.
    monkeypatch.setattr(bc, "ANSWER_GRACE", 0.5)
    page = write_page(tmp_path, "p.html", "<p>busy later</p>",
                      "<script>addEventListener('load', () => setTimeout(() => { for (;;) {} }, 0))</script>")
    assert "page stopped answering" in only(bc.check_page(browser, page, root=tmp_path, timeout=1), "timeout")
    # its tab is given up (the renderer still spins), and the next page is checked in a new one
    clean = write_page(tmp_path, "clean.html", "<p>fine</p>")
    assert check(browser, clean) == []


def test_pages_share_one_tab_and_each_has_its_own_network_log(browser, tmp_path):
    # A page that would reach for the network a second after it loaded: its document is ended
    # (about:blank) before the next page is loaded into the same tab, so the request is never made
    # and the next page's log stays its own.
    late = write_page(tmp_path, "late.html", "<p>late</p>",
                      "<script>addEventListener('load', () => setTimeout("
                      "() => fetch('https://late.example.com/x').catch(() => {}), 1000))</script>")
    clean = write_page(tmp_path, "clean.html", "<p>fine</p>")
    assert check(browser, late) == []
    tab = browser._tab
    assert tab is not None and tab.url == "about:blank"
    assert check(browser, clean) == []
    assert browser._tab is tab   # the same tab: no renderer started per page
    page = write_page(tmp_path, "now.html", "<p>now</p>",
                      "<script>fetch('https://now.example.com/y').catch(() => {})</script>")
    assert "https://now.example.com/y" in only(check(browser, page), "remote request")


def test_page_that_never_loads(browser, tmp_path):
    # It spins a renderer's core for the whole timeout: 1 s is as good a timeout as any for it.
    page = write_page(tmp_path, "p.html", "<p>busy</p><script>for (;;) {}</script>")
    assert "did not finish loading within 1 s" in only(
        bc.check_page(browser, page, root=tmp_path, timeout=1), "timeout")


def test_unreadable_page(browser, tmp_path):
    assert "ERR_FILE_NOT_FOUND" in only(check(browser, tmp_path / "nope.html"), "load failed")


# ------------------------------------------------------------------ clean pages pass
@pytest.mark.parametrize("body, detail", [
    # a printed summary in a box that scrolls: its long line is cut at the box's right edge
    ('<div class="cell_output"><pre style="width: 300px; overflow-x: auto">' + "x = 1, " * 80 + "</pre></div>",
     "pre: its content runs"),
    # an element wider than the column itself
    ('<div style="width: 3000px">a wide line</div>', "px past the right edge of its column: a wide line"),
])
def test_element_wider_than_its_column(browser, tmp_path, body, detail):
    page = write_page(tmp_path, "p.html", body)
    assert detail in only(check(browser, page), "wider than its column")


def test_word_broken_inside_a_table_cell(browser, tmp_path):
    # a fixed-layout table whose narrow column breaks a word anywhere, as the scorecard's did
    page = write_page(tmp_path, "p.html",
                      '<table style="table-layout: fixed; width: 120px"><tr><td style="width: 60px; '
                      'overflow-wrap: break-word">confirmed within limits</td><td>x</td></tr></table>')
    line = only(check(browser, page), "broken word in a table cell")
    # where the word breaks depends on the font; that it breaks, and where it is shown ("confi|rmed"), does not
    assert line.replace("|", "") == 'p.html: broken word in a table cell: td: "confirmed"' and "|" in line


def test_line_breaks_at_spaces_and_hyphens_in_table_cells_are_fine(browser, tmp_path):
    # and an inline box with overflow hidden (as MathJax's inline math spans are) is no box that clips
    page = write_page(tmp_path, "p.html",
                      '<table style="width: 90px"><tr><td>first-order terms of half-integer length</td></tr></table>'
                      '<div style="width: 500px; overflow: hidden"><p>fits</p></div>'
                      '<p>inline <span style="overflow: hidden">math</span> text</p>'
                      # source code that scrolls, and a display formula that scrolls, are not reflowed
                      '<div class="highlight-python"><pre style="width: 200px; overflow-x: auto">' + "x = 1; " * 60 + '</pre></div>'
                      '<mjx-container display="true" style="display: block; width: 200px; overflow-x: auto">'
                      '<mjx-math style="display: inline-block; width: 900px">a long formula</mjx-math></mjx-container>')
    assert check(browser, page) == []


def test_clean_page(browser, tmp_path):
    (tmp_path / "img").mkdir()
    (tmp_path / "img" / "dot.png").write_bytes(tiny_png())
    page = write_page(tmp_path, "p.html", "\n".join([
        '<p><img src="img/dot.png" alt="dot"> <img src="data:image/png;base64,'
        'iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAIAAACQd1PeAAAADElEQVR4nGNgYGAAAAAEAAH2FzhVAAAAAElFTkSuQmCC"></p>',
        '<p>See <a href="https://example.com">example.com</a> and <a href="http://example.org/x.png">x</a>.</p>',
        r"<pre>\(x\) \[y\] $$z$$ \begin{align}</pre> <p><code>\(a\)</code> costs $5.</p>",
        "<p>No traceback here.</p>",
    ]))
    assert check(browser, page) == []


def test_typeset_math_is_clean(browser, mathjax_dir):
    page = write_page(mathjax_dir, "math.html", "\n".join([
        r'<p>Inline <span class="math notranslate nohighlight">\(x^2\)</span>.</p>',
        r'<div class="math notranslate nohighlight" id="equation-a"><span class="eqno">(1)</span>'
        r"\[\begin{aligned} \hat g &= \frac{1}{n}\sum_{i=1}^n g_i \end{aligned}\]</div>",
    ]), MATHJAX_HEAD)
    assert check(browser, page) == []


@pytest.mark.parametrize("head", [
    '<meta http-equiv="Refresh" content="0; url=target.html" />',
    "<script>addEventListener('load', () => { location.href = 'target.html'; })</script>",
])
def test_redirect_is_not_followed(browser, tmp_path, head):
    # Sphinx's index.html is a meta refresh; the checked document must stay the one asked for:
    # its own defect is found, not the one of the page it leads to.
    write_page(tmp_path, "target.html", '<img src="missing.png">')
    page = write_page(tmp_path, "index.html", "<p>$$x$$</p>", head)
    assert only(check(browser, page), "raw TeX in text").startswith("index.html: ")


def test_js_errors_only_when_asked(browser, tmp_path):
    page = write_page(tmp_path, "p.html", "<p>hi</p>\n<script>\nnull.x;\n</script>\n"
                                          "<script>let X = 1;</script><script>let X = 2;</script>")
    assert check(browser, page) == []
    problems = check(browser, page, js_errors=True)
    assert problems == [
        "p.html: JavaScript error: TypeError: Cannot read properties of null (reading 'x') (p.html:7)",
        "p.html: JavaScript error: SyntaxError: Identifier 'X' has already been declared",
    ], problems


def test_problems_of_a_kind_are_capped(browser, tmp_path):
    page = write_page(tmp_path, "p.html", "\n".join(
        rf'<span class="math notranslate nohighlight">\({i}\)</span>' for i in range(bc.MAX_PER_KIND + 3)))
    problems = check(browser, page)
    assert len(problems) == bc.MAX_PER_KIND + 1, problems
    assert all(": raw TeX: math not typeset" in p for p in problems[:-1]), problems
    assert problems[-1] == "p.html: raw TeX: ... and 3 more"


# ------------------------------------------------------------------ whole folders, the script
def test_find_pages_skips_asset_folders(tmp_path):
    for name in ("index.html", "notebooks/a.html", "_static/x.html", "_sources/y.html", "_images/z.html"):
        write_page(tmp_path, name, "")
    assert [p.relative_to(tmp_path).as_posix() for p in bc.find_pages(tmp_path)] == ["index.html", "notebooks/a.html"]


def test_script_exit_codes(browser, tmp_path, monkeypatch, capsys):
    good, bad = tmp_path / "good", tmp_path / "bad"
    write_page(good, "index.html", '<a href="https://example.com">x</a>')
    write_page(good, "sub/page.html", "<p>fine</p><script>undefinedFunction()</script>")
    write_page(bad, "index.html", "<p>fine</p>")
    write_page(bad, "sub/page.html", '<img src="gone.png">')
    write_page(bad, "_static/ignored.html", '<img src="gone.png">')

    # The script as CI runs it, in a process of its own that launches its own Chromium: a problem
    # is printed and exits 1 (what makes the test command fail).
    failed = subprocess.run([sys.executable, str(SCRIPT), str(bad)], capture_output=True, text=True, timeout=120)
    assert failed.returncode == 1, failed
    assert failed.stdout.splitlines() == ["sub/page.html: missing image: sub/gone.png (net::ERR_FILE_NOT_FOUND)"], failed

    # The other exit codes are main()'s return values, which the run above shows reach the shell;
    # main() is run here in this process, on the module's browser (one Chromium launch less each).
    class Shared:
        def __init__(self, executable=None):
            pass

        def __enter__(self):
            return browser

        def __exit__(self, *exc):
            pass  # the module's browser stays open for the tests after this one

    monkeypatch.setattr(bc, "Browser", Shared)

    def run(*args):
        code = bc.main(list(map(str, args)))
        return code, capsys.readouterr().out

    assert run(good) == (0, "2 pages checked, no problems\n")
    code, out = run("--js-errors", good)
    assert code == 1 and out.splitlines() == [
        "sub/page.html: JavaScript error: ReferenceError: undefinedFunction is not defined (sub/page.html:5)"], out


def test_missing_chromium_is_a_clear_failure(tmp_path):
    write_page(tmp_path, "index.html", "")
    with pytest.raises(bc.BrowserError, match="install Debian's chromium package"):
        bc.Browser("/nonexistent/chromium").start()
    [problem] = bc.check_pages(tmp_path, executable="/nonexistent/chromium")
    assert "install Debian's chromium package" in problem
