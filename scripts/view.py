"""`lola view RUN_DIR | FILE.rrd`: open a run's recording in the rerun viewer.

On a desktop the native viewer opens the file (the `rerun` binary that the rerun-sdk wheel
ships, `rerun FILE`). On a machine without a display, `--web` serves rerun's web viewer
instead: the viewer's page over HTTP on 127.0.0.1:PORT (default :data:`DEFAULT_WEB_PORT`,
rerun's own default) and the recording over gRPC on 127.0.0.1:PORT+1, which the page, running
in the browser, connects to (`?url=rerun+http://127.0.0.1:PORT+1/proxy`). Both listen on the
loopback interface only: from another machine, reach them through an ssh tunnel of both
ports. The server keeps running until Ctrl-C (exit code 130) or SIGTERM/SIGHUP (128 + the
signal's number); it is then stopped, so the ports are free again.

Bad input (no such path, a folder without recording.rrd, a file that is not a recording, a
taken port, no display for the native viewer) is a `UsageError`: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from urllib.parse import quote

from scripts.exceptions import UsageError

#: The file `lola run` writes in its output folder (`sim.episode_setup`).
RECORDING_NAME = "recording.rrd"
#: How an `.rrd` file starts (rerun's header `RRF2`; `RRF0`/`RRF1` are older versions).
RRD_MAGIC = b"RRF"
#: The web viewer's HTTP port [-] (rerun's default, `rerun --web-viewer-port`); the recording
#: is served over gRPC on the next port.
DEFAULT_WEB_PORT = 9090
#: The only interface the servers listen on.
LOOPBACK = "127.0.0.1"
#: At most this many run folders and .rrd files are named in a folder's error message.
MAX_LISTED = 10
#: How long rerun may take to start listening on both ports [s].
START_TIMEOUT_S = 30.0
#: How long rerun may take to exit after SIGTERM before it is killed [s].
STOP_TIMEOUT_S = 5.0

_VALID_INPUT = (
    "give a run folder (one with recording.rrd, as 'lola run --out DIR' writes) or an .rrd file"
)


class _Stopped(BaseException):
    """SIGTERM or SIGHUP arrived while a viewer ran (raised by the signal handler, so that the
    viewer is stopped on the way out, as on Ctrl-C)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def port_number(text: str) -> int:
    """`--port`: the web viewer's TCP port, 1 to 65534 (the recording takes the next one)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got '{text}'") from None
    if not 1 <= value <= 65534:
        raise argparse.ArgumentTypeError(
            f"expected a port 1-65534 (the recording is served on the next port), got {value}"
        )
    return value


def resolve_recording(arg: str) -> Path:
    """The `.rrd` file that `arg` names: a run folder's recording.rrd, or the file itself.

    Raises:
        UsageError: `arg` does not exist, is a folder without recording.rrd, or is a file
            that is not an `.rrd` recording; the message lists what the folder holds.
    """
    path = Path(arg)
    if not path.exists():
        raise UsageError(f"'{arg}' does not exist; {_VALID_INPUT}")
    if path.is_dir():
        recording = path / RECORDING_NAME
        if not recording.is_file():
            raise UsageError(
                f"'{arg}' has no {RECORDING_NAME}; {_folder_contents(path)}{_VALID_INPUT}"
            )
        path = recording
    elif path.suffix.lower() != ".rrd":
        hint = ""
        if (path.parent / RECORDING_NAME).is_file():
            hint = f" (its folder has one: 'lola view {path.parent}')"
        raise UsageError(f"'{arg}' is not an .rrd file; {_VALID_INPUT}{hint}")
    try:
        with path.open("rb") as f:
            head = f.read(len(RRD_MAGIC))
    except OSError as err:
        raise UsageError(f"cannot read '{path}': {err.strerror}; {_VALID_INPUT}") from err
    if head != RRD_MAGIC:
        found = f"its first bytes are {head!r}" if head else "it is empty"
        raise UsageError(
            f"'{path}' is not a rerun recording ({found}, not rerun's header "
            f"{RRD_MAGIC.decode()}...); {_VALID_INPUT}"
        )
    return path


def _folder_contents(folder: Path) -> str:
    """The run folders and .rrd files in `folder`, as the start of a hint ("" if none)."""
    runs = sorted(d.name for d in folder.iterdir() if (d / RECORDING_NAME).is_file())
    files = sorted(f.name for f in folder.glob("*.rrd") if f.is_file())
    parts = []
    for what, names in (("run folders", runs), (".rrd files", files)):
        if names:
            more = f" and {len(names) - MAX_LISTED} more" if len(names) > MAX_LISTED else ""
            parts.append(f"{what} in it: {names[:MAX_LISTED]}{more}; ")
    return "".join(parts)


def has_display() -> bool:
    """Whether the native viewer can open a window: always on macOS and Windows; elsewhere
    (X11, Wayland) when DISPLAY, WAYLAND_DISPLAY or WAYLAND_SOCKET is set (what winit needs)."""
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def rerun_executable() -> Path:
    """The `rerun` binary of the installed rerun-sdk wheel (`rerun_cli`'s), not whatever
    `rerun` is first on PATH."""
    import rerun_cli

    folder = Path(rerun_cli.__file__).parent
    app = folder / "Rerun.app" / "Contents" / "MacOS" / "Rerun"
    if sys.platform == "darwin" and app.is_file():
        return app
    exe = folder / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
    if not exe.is_file():
        raise UsageError(
            f"rerun's viewer binary is missing ({exe}); reinstall it: "
            "pip install --force-reinstall rerun-sdk"
        )
    return exe


def native_command(recording: Path) -> list[str]:
    """The native viewer on `recording`; its own gRPC server (for SDKs) on loopback only."""
    return [str(rerun_executable()), str(recording), "--bind", LOOPBACK]


def web_command(recording: Path, web_port: int) -> list[str]:
    """rerun serving the web viewer on `web_port` and `recording` on `web_port + 1`."""
    return [
        str(rerun_executable()),
        str(recording),
        "--serve-web",
        "--bind",
        LOOPBACK,
        "--web-viewer-port",
        str(web_port),
        "--port",
        str(web_port + 1),
    ]


def viewer_url(web_port: int) -> str:
    """The address to open: the web viewer's page, told where the recording is served."""
    data = f"rerun+http://{LOOPBACK}:{web_port + 1}/proxy"
    return f"http://{LOOPBACK}:{web_port}/?url={quote(data, safe='')}"


def check_ports_free(web_port: int) -> None:
    """Raise UsageError unless `web_port` and `web_port + 1` can be listened on at 127.0.0.1."""
    for port in (web_port, web_port + 1):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            # as rerun's listener does: a closed connection in TIME_WAIT does not count
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind((LOOPBACK, port))
            except OSError as err:
                what = (
                    "is taken"
                    if err.errno == errno.EADDRINUSE
                    else f"cannot be used ({err.strerror})"
                )
                raise UsageError(
                    f"port {port} on {LOOPBACK} {what}; the web viewer needs --port N and "
                    f"N+1 free (now {web_port} and {web_port + 1}): choose another --port"
                ) from err


def _rerun_env() -> dict[str, str]:
    """The environment for rerun: its warnings and errors only, unless RUST_LOG says more."""
    return {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")}


def _listening(ports: tuple[int, ...]) -> bool:
    for port in ports:
        try:
            socket.create_connection((LOOPBACK, port), timeout=0.5).close()
        except OSError:
            return False
    return True


def _wait_listening(child: subprocess.Popen, ports: tuple[int, ...], timeout_s: float) -> bool:
    """Whether `child` listens on all `ports` within `timeout_s` [s] (False if it exits)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if child.poll() is not None:
            return False
        if _listening(ports):
            return True
        time.sleep(0.1)
    return False


def _stop(child: subprocess.Popen) -> None:
    """End `child` (SIGTERM, then SIGKILL after STOP_TIMEOUT_S) and reap it."""
    if child.poll() is None:
        child.terminate()
        try:
            child.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()


def _die_with_parent():
    """On Linux, a function for `Popen(preexec_fn=...)` after which the kernel sends the child
    SIGTERM when this process ends, even by SIGKILL, so that no rerun server is left holding
    the ports; None elsewhere."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    prctl = ctypes.CDLL(None, use_errno=True).prctl  # looked up before the fork
    pr_set_pdeathsig = 1  # <linux/prctl.h>
    return lambda: prctl(pr_set_pdeathsig, signal.SIGTERM)


def _run_until_stopped(argv: list[str], body: Callable[[subprocess.Popen], int]) -> int:
    """Start `argv` and return `body(child)`, the exit code, unless the user stops it first.

    Ctrl-C gives 130, SIGTERM/SIGHUP 128 + the signal's number, each with one line on
    stderr; the child is stopped in every case.
    """

    def stopped(signum, frame):
        raise _Stopped(signum)

    catch = [s for s in (signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None]
    previous = {s: signal.signal(s, stopped) for s in catch}
    child = None
    try:
        child = subprocess.Popen(
            argv, env=_rerun_env(), stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent()
        )
        return body(child)
    except KeyboardInterrupt:
        print("lola view: stopped (Ctrl-C)", file=sys.stderr)
        return 130
    except _Stopped as stop:
        print(f"lola view: stopped ({signal.Signals(stop.signum).name})", file=sys.stderr)
        return 128 + stop.signum
    finally:
        if child is not None:
            _stop(child)
        for s, handler in previous.items():
            signal.signal(s, handler)


def _exit_code(code: int) -> int:
    """A child's exit code as this process's: a child ended by signal N (-N) as 128 + N."""
    return 128 - code if code < 0 else code


def serve_web(recording: Path, web_port: int) -> int:
    """Serve `recording` in rerun's web viewer on 127.0.0.1:`web_port` (data on the next
    port) and print the address to open; runs until stopped."""
    check_ports_free(web_port)
    ports = (web_port, web_port + 1)

    def serve(child: subprocess.Popen) -> int:
        if not _wait_listening(child, ports, START_TIMEOUT_S):
            code = child.poll()
            why = (
                f"exited with code {code}"
                if code is not None
                else f"did not listen within {START_TIMEOUT_S:.0f} s"
            )
            print(
                f"lola view: rerun {why} before serving on ports {ports[0]} and {ports[1]} "
                "(see its message above)",
                file=sys.stderr,
            )
            return 1
        print(f"open {viewer_url(web_port)}  (Ctrl-C stops the viewer)", flush=True)
        code = child.wait()
        print(f"lola view: the rerun server exited with code {code}", file=sys.stderr)
        return _exit_code(code) or 1

    return _run_until_stopped(web_command(recording, web_port), serve)


def open_native(recording: Path) -> int:
    """Open `recording` in the native viewer; returns when its window is closed."""
    if not has_display():
        raise UsageError(
            "no display (DISPLAY, WAYLAND_DISPLAY and WAYLAND_SOCKET are unset) for the native "
            "viewer; serve the web viewer instead: lola view PATH --web [--port N]"
        )

    def view(child: subprocess.Popen) -> int:
        code = child.wait()
        if code != 0:
            print(
                f"lola view: the rerun viewer exited with code {code}; without a working "
                "display, use: lola view PATH --web [--port N]",
                file=sys.stderr,
            )
        return _exit_code(code)

    return _run_until_stopped(native_command(recording), view)


def cmd_view(args: argparse.Namespace) -> int:
    recording = resolve_recording(args.path)
    if args.web:
        return serve_web(recording, DEFAULT_WEB_PORT if args.port is None else args.port)
    if args.port is not None:
        raise UsageError(f"--port {args.port} only applies with --web (the web viewer's port)")
    return open_native(recording)


def add_view_parser(sub) -> None:
    """Add `lola view` to the `lola` sub-command parsers."""
    p = sub.add_parser("view", help="open a run's recording in the rerun viewer")
    p.add_argument(
        "path",
        metavar="RUN_DIR|FILE.rrd",
        help="a run folder (its recording.rrd, as 'lola run --out DIR' writes) or an .rrd file",
    )
    p.add_argument(
        "--web",
        action="store_true",
        help="no window: serve rerun's web viewer on 127.0.0.1 and print the address to open "
        "(for a machine without a display; reach it through an ssh tunnel)",
    )
    p.add_argument(
        "--port",
        type=port_number,
        metavar="N",
        help=f"with --web: the web viewer's HTTP port (default {DEFAULT_WEB_PORT}); the "
        "recording is served over gRPC on N+1",
    )
    p.set_defaults(func=cmd_view)
