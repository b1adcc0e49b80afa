"""`lola view`: the web viewer really serves the given recording on the given port, bound
to loopback, and stops on Ctrl-C/SIGTERM; bad input and a missing display are one line and
exit code 2. Each `lola` is a subprocess, as a user runs it; nothing here needs a display.
"""

from __future__ import annotations

import os
import selectors
import signal
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
import warnings
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import pytest
import rerun as rr
from rerun.chunk import RrdReader

from scripts.view import DEFAULT_WEB_PORT, rerun_executable

ROOT = Path(__file__).resolve().parent.parent
#: Bound on each wait below [s]; a test starts at most one viewer, so it stays under a minute.
WAIT_S = 60.0  # more than lola view's own START_TIMEOUT_S (30 s) and Python's start-up
HTTP_TIMEOUT_S = 5.0


def _no_display_env() -> dict[str, str]:
    """This environment without a display (DISPLAY, WAYLAND_DISPLAY, WAYLAND_SOCKET)."""
    hidden = ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")
    return {k: v for k, v in os.environ.items() if k not in hidden}


def lola(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "scripts.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=60,
    )


def _default_sigint():
    # A job started in the background by a non-interactive shell (as CI may start pytest)
    # inherits SIGINT ignored, and Python then leaves it ignored: give the child the default,
    # so that it sees Ctrl-C as a user's terminal sends it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_view(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "scripts.cli", "view", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=_no_display_env(),
        preexec_fn=_default_sigint,
        start_new_session=True,  # its own process group: see `kill_all`
    )


def kill_all(proc: subprocess.Popen) -> None:
    """After a failure: kill `lola view` and its rerun (the group), whose pipes are shared."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.communicate(timeout=WAIT_S)


def first_line(proc: subprocess.Popen, timeout_s: float = WAIT_S) -> str:
    """The first line `proc` prints on stdout, within `timeout_s` [s] (the numba-free `lola
    view` starts in a few seconds)."""
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout_s):
            kill_all(proc)
            pytest.fail(f"no line from lola view within {timeout_s} s")
    return proc.stdout.readline()


def stop(proc: subprocess.Popen, sig: int) -> tuple[int, str]:
    """Send `sig`; the exit code and stderr (killed, and the test failed, if it hangs)."""
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=WAIT_S)
    except subprocess.TimeoutExpired:
        kill_all(proc)
        pytest.fail(f"lola view did not exit within {WAIT_S} s of signal {sig}")
    return proc.returncode, err


def free_port_pair() -> int:
    """A port N with N and N+1 free on 127.0.0.1 (not the default, so that --port is used)."""
    for _ in range(100):
        with socket.socket() as a:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            if port in (DEFAULT_WEB_PORT, DEFAULT_WEB_PORT - 1) or port >= 65535:
                continue
            with socket.socket() as b:
                try:
                    b.bind(("127.0.0.1", port + 1))
                except OSError:
                    continue
        return port
    pytest.fail("no two free consecutive ports on 127.0.0.1")


def port_is_free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def listening_addresses(port: int) -> set[str]:
    """The local addresses (kernel hex, 0100007F = 127.0.0.1) of the TCP sockets listening on
    `port`, IPv4 and IPv6, from /proc/net/tcp{,6}."""
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            address, hex_port = fields[1].split(":")
            if fields[3] == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                out.add(address)
    return out


def contents(path: Path) -> tuple[list[tuple[str, str]], set[str]]:
    """(application id, recording id) of each recording in an .rrd file, and its chunk ids."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a download in progress has no footer yet
        reader = RrdReader(path)
        stores = [(s.application_id, s.recording_id) for s in reader.recordings()]
        return stores, {c.id for c in reader.stream()}


@pytest.fixture
def recording(tmp_path) -> Path:
    """A small run folder: recording.rrd with a random recording id, a point cloud on
    `sim_time` and a static box."""
    run = tmp_path / "run"
    run.mkdir()
    rec = rr.RecordingStream("lola", recording_id=str(uuid.uuid4()))
    rec.save(run / "recording.rrd")
    rec.log("world/box", rr.Boxes3D(half_sizes=[[0.1, 0.2, 0.3]]), static=True)
    for k in range(5):
        rec.set_time("sim_time", duration=0.1 * k)
        rec.log("world/points", rr.Points3D([[k, 0.0, 0.0], [0.0, k, 0.0]]))
    rec.disconnect()
    return run


def download_until_complete(proxy_url: str, expected: set[str], out_dir: Path) -> Path:
    """Stream the served data with `rerun download` until it holds the `expected` chunk ids
    (the proxy never ends its stream, so the download is stopped then)."""
    out_dir.mkdir()
    download = subprocess.Popen(
        [str(rerun_executable()), "download", proxy_url, "-o", str(out_dir)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    path = out_dir / "output.rrd"
    deadline = time.monotonic() + WAIT_S
    try:
        while time.monotonic() < deadline:
            time.sleep(0.2)
            if not path.is_file():
                continue
            try:
                if contents(path)[1] >= expected:
                    return path
            except Exception:  # a message still half written: read again
                continue
        pytest.fail(f"the data at {proxy_url} did not hold the recording within {WAIT_S} s")
    finally:
        download.kill()
        download.wait(WAIT_S)


def test_web_serves_the_recording_on_the_port_until_ctrl_c(recording, tmp_path):
    port = free_port_pair()
    proc = start_view(recording, "--web", "--port", port)
    try:
        line = first_line(proc)
        assert line.startswith(f"open http://127.0.0.1:{port}/?url="), line
        url = line.split()[1]
        # the viewer's page and its program, over real HTTP
        with urllib.request.urlopen(url, timeout=HTTP_TIMEOUT_S) as page:
            assert page.status == 200
            html = page.read().decode()
        assert "re_viewer.js" in html
        js_url = f"http://127.0.0.1:{port}/re_viewer.js"
        with urllib.request.urlopen(js_url, timeout=HTTP_TIMEOUT_S) as js:
            assert js.status == 200 and len(js.read()) > 10_000
        # the page is told to load the data from the next port, which serves this file
        (proxy_url,) = parse_qs(urlsplit(url).query)["url"]
        assert proxy_url == f"rerun+http://127.0.0.1:{port + 1}/proxy"
        # both servers listen on loopback only
        assert listening_addresses(port) == {"0100007F"}
        assert listening_addresses(port + 1) == {"0100007F"}
        stores, chunks = contents(recording / "recording.rrd")
        served = download_until_complete(proxy_url, chunks, tmp_path / "download")
        assert contents(served) == (stores, chunks)
    except BaseException:
        kill_all(proc)
        raise
    code, err = stop(proc, signal.SIGINT)
    assert code == 130
    assert "Traceback" not in err
    assert err.strip().splitlines() == ["lola view: stopped (Ctrl-C)"], err
    assert port_is_free(port) and port_is_free(port + 1)  # rerun was stopped too


def test_web_stops_on_sigterm(recording):
    port = free_port_pair()
    proc = start_view(recording / "recording.rrd", "--web", "--port", port)
    try:
        assert first_line(proc).startswith(f"open http://127.0.0.1:{port}/")
    except BaseException:
        kill_all(proc)
        raise
    code, err = stop(proc, signal.SIGTERM)
    assert code == 128 + signal.SIGTERM
    assert err.strip().splitlines() == ["lola view: stopped (SIGTERM)"], err
    assert port_is_free(port) and port_is_free(port + 1)


def test_web_server_ends_with_lola_even_on_sigkill(recording):
    # SIGKILL gives lola no chance to stop rerun: the kernel must (PR_SET_PDEATHSIG).
    port = free_port_pair()
    proc = start_view(recording, "--web", "--port", port)
    try:
        assert first_line(proc).startswith(f"open http://127.0.0.1:{port}/")
        proc.kill()  # lola only, not its process group
        proc.wait(WAIT_S)
        deadline = time.monotonic() + WAIT_S
        while not (port_is_free(port) and port_is_free(port + 1)):
            assert time.monotonic() < deadline, "rerun outlived lola"
            time.sleep(0.2)
    finally:
        kill_all(proc)


@pytest.mark.parametrize("taken", [0, 1])
def test_web_taken_port_is_one_line_and_exit_2(recording, taken):
    port = free_port_pair()
    with socket.socket() as s:
        s.bind(("127.0.0.1", port + taken))
        s.listen()
        r = lola("view", recording, "--web", "--port", port, env=_no_display_env())
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert f"port {port + taken} on 127.0.0.1 is taken" in r.stderr
    assert "--port" in r.stderr


def test_web_default_port_is_9090(recording):
    # Holds 9090 (or finds it taken already): the command must try 9090 and say so, without
    # serving anything on this machine's real default port.
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", DEFAULT_WEB_PORT))
            s.listen()
        except OSError:
            pass  # taken by someone else: the same answer is expected
        r = lola("view", recording, "--web", env=_no_display_env())
    assert DEFAULT_WEB_PORT == 9090
    assert r.returncode == 2
    assert "port 9090 on 127.0.0.1 is taken" in r.stderr, r.stderr


def test_no_display_is_one_line_and_exit_2(recording):
    r = lola("view", recording, env=_no_display_env())
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "no display" in r.stderr and "--web" in r.stderr
    assert "winit" not in r.stderr


def test_native_viewer_is_started_on_the_file(recording):
    # A display that does not exist: the check passes, rerun's native viewer starts and
    # cannot open its window; lola reports that with the --web alternative, no traceback.
    display = next(n for n in range(7300, 7400) if not Path(f"/tmp/.X11-unix/X{n}").exists())
    env = {**_no_display_env(), "DISPLAY": f":{display}"}
    r = lola("view", recording, env=env)
    assert r.returncode not in (0, 2), r.stderr
    assert "Traceback" not in r.stderr
    assert "X server" in r.stderr or "display" in r.stderr.lower()
    assert r.stderr.strip().splitlines()[-1].startswith("lola view: the rerun viewer exited")
    assert "--web" in r.stderr


@pytest.mark.parametrize(
    "make, args, needles",
    [
        (None, [], ["does not exist", "run folder", ".rrd file"]),
        ("empty_dir", [], ["has no recording.rrd", "run folder", ".rrd file"]),
        ("outputs", [], ["has no recording.rrd", "run folders in it: ['flat']"]),
        ("summary", [], ["is not an .rrd file", "its folder has one: 'lola view"]),
        ("not_rrd", [], ["is not a rerun recording", "first bytes"]),
        ("empty_rrd", [], ["is not a rerun recording", "it is empty"]),
        ("run", ["--port", "0"], ["--port", "1-65534"]),
        ("run", ["--port", "65535"], ["--port", "1-65534"]),
        ("run", ["--port", "http"], ["--port", "expected a port number"]),
        ("run", ["--port", "9100"], ["only applies with --web"]),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, recording, make, args, needles):
    (tmp_path / "empty_dir").mkdir()
    (tmp_path / "outputs").mkdir()
    (tmp_path / "outputs" / "flat").mkdir()
    (recording / "recording.rrd").rename(tmp_path / "outputs" / "flat" / "recording.rrd")
    (tmp_path / "outputs" / "flat" / "summary.json").write_text("{}")
    (tmp_path / "not_rrd.rrd").write_text('{"not": "a recording"}')
    (tmp_path / "empty.rrd").write_bytes(b"")
    target = {
        None: tmp_path / "missing",
        "empty_dir": tmp_path / "empty_dir",
        "outputs": tmp_path / "outputs",
        "summary": tmp_path / "outputs" / "flat" / "summary.json",
        "not_rrd": tmp_path / "not_rrd.rrd",
        "empty_rrd": tmp_path / "empty.rrd",
        "run": tmp_path / "outputs" / "flat",
    }[make]
    r = lola("view", target, *args, env=_no_display_env())
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    for needle in needles:
        assert needle in r.stderr, r.stderr


def test_a_folder_of_many_runs_names_ten_and_counts_the_rest(tmp_path, recording):
    runs = tmp_path / "outputs"
    for k in range(12):
        (runs / f"run_{k:02d}").mkdir(parents=True)
        (runs / f"run_{k:02d}" / "recording.rrd").write_bytes(b"RRF2")
    r = lola("view", runs, env=_no_display_env())
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "'run_09'] and 2 more;" in r.stderr and "run_10" not in r.stderr
