#!/usr/bin/env python3
"""Survey how the `eyelevel` binary copes with bad input.

Runs the built binary on a few hundred kinds of careless or hostile input (truncated and
corrupted images, absurd header sizes, FIFOs and devices instead of files, absurd option values,
tampered LDI folders, outputs that would overwrite inputs, usage errors, bad data folders for
`eval depth` and `eval pairs`) and prints a Markdown table of the outcomes per class of bad input,
then the details of every case that did not end in a clean error.

Outcomes of a case:
  clean error     exit code 1 or 2 and stdout+stderr is exactly one line starting "eyelevel: "
  accepted        exit code 0 (listed one by one: a human judges whether that was right)
  multi-line      non-zero exit but not exactly one output line (more, or none at all)
  crash           killed by a signal, or an exit code other than 0, 1 and 2
  hang            still running after the timeout (the process group is killed)
and, counted on top of those:
  partial file    a failed run left a new file in its case folder, or any run left a name
                  containing ".eyelevel-tmp", ".eyelevel-old" or ".tmp" in the work folder
  input modified  a file or folder that existed before the run changed (bytes, type or mode)

It is a survey, not a test: the exit status is 0 whatever it finds (1 only if the script itself
fails, e.g. the fixtures cannot be made). Fixtures are made with the binary itself from
examples/room at 64x32, so a case takes about a second, mostly the binary's start-up (the
external eval cases that reach the networks take a few): the ~520 cases take about 16 minutes on a
2-core machine (use --only to rerun a class). The binary is
copied into the work folder first, so a rebuild during the survey does not disturb it.

Usage:
  python3 scripts/try-bad-inputs.py --bin build/src/eyelevel/tools/eyelevel
  python3 scripts/try-bad-inputs.py --json out/bad-inputs.json --keep --only 'LDI manifest'
"""

import argparse
import hashlib
import json
import math
import os
import random
import re
import resource
import shlex
import shutil
import signal
import stat
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "room"
TEMP_MARKERS = (".eyelevel-tmp", ".eyelevel-old", ".tmp")
OUTCOMES = ("clean", "accepted", "multi-line", "crash", "hang")


# ----------------------------------------------------------------------------------------------
# Writing and tampering with image files by hand (standard library only).
# ----------------------------------------------------------------------------------------------

def png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def write_png(path: Path, width: int, height: int, pixel: Callable[[int, int], tuple],
              color_type: int = 0, bit_depth: int = 8) -> None:
    """A non-interlaced PNG; pixel(x, y) gives the channel values (grey: 1, RGB: 3, RGBA: 4)."""
    fmt = ">H" if bit_depth == 16 else ">B"
    raw = bytearray()
    for y in range(height):
        raw.append(0)  # Filter type "none".
        for x in range(width):
            for v in pixel(x, y):
                raw += struct.pack(fmt, v)
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) +
                     png_chunk(b"IDAT", zlib.compress(bytes(raw))) + png_chunk(b"IEND", b""))


def patch_png_size(data: bytes, width: int, height: int) -> bytes:
    """The PNG with its IHDR width and height replaced (and the chunk's CRC fixed)."""
    out = bytearray(data)
    out[16:24] = struct.pack(">II", width, height)
    out[29:33] = struct.pack(">I", zlib.crc32(bytes(out[12:29])))
    return bytes(out)


def gradient_rgb(x: int, y: int, w: int, h: int) -> tuple:
    """A smooth test colour in [0, 1]."""
    return (x / max(1, w - 1), y / max(1, h - 1), 0.5 + 0.4 * math.sin(x * 0.3))


def write_hdr(path: Path, width: int, height: int) -> None:
    """A flat (not run-length encoded) Radiance RGBE file of a gradient."""
    body = bytearray()
    for y in range(height):
        for x in range(width):
            rgb = gradient_rgb(x, y, width, height)
            v = max(rgb)
            if v < 1e-32:
                body += b"\0\0\0\0"
                continue
            mantissa, exponent = math.frexp(v)
            scale = mantissa * 256.0 / v
            body += bytes([min(255, int(c * scale)) for c in rgb] + [exponent + 128])
    header = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n".encode()
    path.write_bytes(header + body)


def write_tiff(path: Path, width: int, height: int, header_size: Optional[tuple] = None) -> None:
    """An uncompressed 8-bit RGB baseline TIFF of a gradient (one strip). header_size lies about
    the size in the IFD while the strip keeps the real pixels."""
    pixels = bytearray()
    for y in range(height):
        for x in range(width):
            pixels += bytes(int(255 * c) for c in gradient_rgb(x, y, width, height))
    hw, hh = header_size or (width, height)
    entries = 10
    ifd_size = 2 + 12 * entries + 4
    bits_offset = 8 + ifd_size
    pixel_offset = bits_offset + 6

    def short(tag, value):
        return struct.pack("<HHI", tag, 3, 1) + struct.pack("<HH", value, 0)

    def long(tag, value):
        return struct.pack("<HHII", tag, 4, 1, value)

    ifd = struct.pack("<H", entries) + b"".join([
        long(256, hw), long(257, hh),
        struct.pack("<HHII", 258, 3, 3, bits_offset),  # BitsPerSample 8,8,8
        short(259, 1), short(262, 2),  # No compression, RGB.
        long(273, pixel_offset), short(277, 3), long(278, hh), long(279, len(pixels)),
        short(284, 1),
    ]) + struct.pack("<I", 0)
    path.write_bytes(b"II" + struct.pack("<HI", 42, 8) + ifd + struct.pack("<HHH", 8, 8, 8) +
                     bytes(pixels))


def write_exr(path: Path, width: int, height: int, channels: dict) -> None:
    """An uncompressed scan-line float OpenEXR file. channels maps a name ("Y" or "B", "G", "R")
    to a function value(x, y)."""
    names = sorted(channels)

    def attr(name, kind, value):
        return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value

    # Per channel: name, pixel type 2 (FLOAT), pLinear 0, 3 reserved bytes, x/y sampling 1.
    chlist = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1)
                      for n in names) + b"\0"
    box = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    header = (b"\x76\x2f\x31\x01" + struct.pack("<i", 2) +
              attr("channels", "chlist", chlist) + attr("compression", "compression", b"\0") +
              attr("dataWindow", "box2i", box) + attr("displayWindow", "box2i", box) +
              attr("lineOrder", "lineOrder", b"\0") +
              attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)) +
              attr("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0)) +
              attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    lines = []
    for y in range(height):
        data = b"".join(struct.pack("<f", channels[n](x, y)) for n in names for x in range(width))
        lines.append(struct.pack("<ii", y, len(data)) + data)
    offset = len(header) + 8 * height
    table = bytearray()
    for line in lines:
        table += struct.pack("<Q", offset)
        offset += len(line)
    path.write_bytes(header + bytes(table) + b"".join(lines))


def exr_header_end(data: bytes) -> int:
    """Offset just past the attribute list of a single-part OpenEXR file."""
    pos = 8
    while data[pos] != 0:
        pos = data.index(b"\0", pos) + 1  # Name.
        pos = data.index(b"\0", pos) + 1  # Type.
        (size,) = struct.unpack_from("<i", data, pos)
        pos += 4 + size
    return pos + 1


def patch_exr_window(data: bytes, box: tuple, which: str = "dataWindow") -> bytes:
    """The EXR with its dataWindow (or displayWindow) attribute replaced by box (xmin, ymin,
    xmax, ymax)."""
    key = which.encode() + b"\0box2i\0"
    pos = data.index(key) + len(key)
    out = bytearray(data)
    out[pos + 4:pos + 20] = struct.pack("<iiii", *box)
    return bytes(out)


def body_start(fmt: str, data: bytes) -> int:
    """Where the pixel data roughly starts, so random flips hit the body, not the header."""
    if fmt == "png":
        return 33  # Signature + IHDR.
    if fmt == "jpg":
        sos = data.find(b"\xff\xda")
        return sos + 2 if sos > 0 else len(data) // 4
    if fmt == "exr":
        return exr_header_end(data)
    if fmt == "hdr":
        return data.index(b"+X") + data[data.index(b"+X"):].index(b"\n") + 1
    if fmt == "tif":
        return 8 + 2 + 12 * 10 + 4 + 6
    return len(data) // 4


def flip_bytes(data: bytes, start: int, seed: int, count: int = 16) -> bytes:
    rng = random.Random(seed)
    out = bytearray(data)
    for _ in range(count):
        pos = rng.randrange(start, len(out))
        out[pos] ^= rng.randrange(1, 256)
    return bytes(out)


# ----------------------------------------------------------------------------------------------
# Snapshots of folders: what changed during a run.
# ----------------------------------------------------------------------------------------------

def signature(path: Path) -> tuple:
    """What a path is, without following links or reading FIFOs and devices."""
    try:
        st = os.lstat(path)
    except OSError:
        return ("missing",)
    mode = stat.S_IMODE(st.st_mode)
    if stat.S_ISLNK(st.st_mode):
        return ("link", os.readlink(path))
    if stat.S_ISREG(st.st_mode):
        h = hashlib.sha256()
        try:
            with open(path, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
        except OSError as e:
            return ("file", mode, st.st_size, f"unreadable: {e.strerror}")
        return ("file", mode, h.hexdigest())
    if stat.S_ISDIR(st.st_mode):
        return ("dir", mode)
    if stat.S_ISFIFO(st.st_mode):
        return ("fifo", mode)
    return ("other", st.st_mode)


def snapshot(root: Path) -> dict:
    """Relative path -> signature of everything under root (root itself included as ".")."""
    result = {".": signature(root)}
    if not root.is_dir() or root.is_symlink():
        return result
    for folder, dirs, files in os.walk(root):  # Never follows links.
        for name in dirs + files:
            p = Path(folder) / name
            result[str(p.relative_to(root))] = signature(p)
    return result


def temp_names(root: Path) -> set:
    """Names under root that look like a temporary file or folder left behind."""
    found = set()
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            if any(marker in name for marker in TEMP_MARKERS):
                found.add(str((Path(folder) / name).relative_to(root)))
    return found


def kind_of(path: Path) -> str:
    return signature(path)[0]


# ----------------------------------------------------------------------------------------------
# Cases and running them.
# ----------------------------------------------------------------------------------------------

@dataclass
class Case:
    cls: str                   # Bad-input class (a row of the table).
    name: str                  # Short unique name.
    args: list                 # Arguments after the binary.
    folder: Path               # The case's own folder (its outputs and tampered copies).
    may_change: list = field(default_factory=list)  # Pre-existing paths a run may replace.
    note: Optional[Callable[[], str]] = None  # After the run: extra facts for the report.
    timeout: Optional[float] = None           # Overrides --timeout.


@dataclass
class Result:
    cls: str
    name: str
    cmd: str
    outcome: str
    rc: Optional[int]
    seconds: float
    output: str
    partial: list = field(default_factory=list)
    modified: list = field(default_factory=list)
    notes: str = ""


def limit_child(mem_limit_gb: float) -> Callable[[], None]:
    """preexec_fn: no core files in the work folder; an address-space cap so a runaway decoder
    fails with an allocation error instead of taking the machine's memory."""
    def apply():
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        if mem_limit_gb > 0:
            cap = int(mem_limit_gb * (1 << 30))
            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    return apply


def run_binary(argv: list, cwd: Path, timeout: float, mem_limit_gb: float):
    """(return code or None on timeout, output, seconds). The process runs in its own session so
    that the whole group can be killed."""
    start = time.monotonic()
    proc = subprocess.Popen(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True,
                            preexec_fn=limit_child(mem_limit_gb))
    try:
        out, _ = proc.communicate(timeout=timeout)
        rc = proc.returncode
    except subprocess.TimeoutExpired:
        rc = None
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, _ = proc.communicate()
    # Anything the binary started and left running goes too.
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    return rc, out.decode("utf-8", "replace"), time.monotonic() - start


def classify(rc: Optional[int], output: str) -> str:
    if rc is None:
        return "hang"
    if rc < 0 or rc not in (0, 1, 2):
        return "crash"
    if rc == 0:
        return "accepted"
    lines = output.splitlines()
    if len(lines) == 1 and lines[0].startswith("eyelevel: "):
        return "clean"
    return "multi-line"


class Survey:
    def __init__(self, binary: Path, work: Path, timeout: float, mem_limit_gb: float):
        # Run a private copy, so that a rebuild during the survey cannot swap the binary under
        # it; commands are reported with the original path (the copy finds models/ and the
        # viewer through the source tree, like the original).
        self.shown_bin = binary
        (work / "bin").mkdir()
        self.bin = work / "bin" / "eyelevel"
        shutil.copy2(binary, self.bin)
        self.work = work
        self.timeout = timeout
        self.mem_limit_gb = mem_limit_gb
        self.fix = work / "fix"
        self.cases_dir = work / "cases"
        self.cases: list = []
        self.skipped: list = []  # (class, name, why)
        self.folders = 0

    # -- helpers for building cases --

    def p(self, name: str) -> str:
        """Path of a fixture, as a string."""
        return str(self.fix / name)

    def new_folder(self, cls: str, name: str) -> Path:
        self.folders += 1
        slug = re.sub(r"[^A-Za-z0-9_-]+", "-", f"{self.folders:03d}-{name}")[:60]
        folder = self.cases_dir / slug
        folder.mkdir(parents=True)
        return folder

    def add(self, cls: str, name: str, make_args: Callable[[Path], list], **kw) -> Case:
        """Adds a case; make_args(folder) builds any tampered input inside the case's folder and
        returns the arguments."""
        folder = self.new_folder(cls, name)
        case = Case(cls, name, [], folder)
        try:
            result = make_args(folder)
        except Exception as e:  # A case we could not set up is reported, never fatal.
            self.skipped.append((cls, name, f"setup failed: {e!r}"))
            return case
        if isinstance(result, tuple):  # (args, extra fields)
            case.args, extra = result
            kw.update(extra)
        else:
            case.args = result
        for key, value in kw.items():
            setattr(case, key, value)
        self.cases.append(case)
        return case

    def skip(self, cls: str, name: str, why: str) -> None:
        self.skipped.append((cls, name, why))

    # -- fixtures --

    def make_fixtures(self) -> None:
        """pano.{png,jpg,exr} + depth.exr + labels.png made by `adapt` from examples/room at
        64x32; pano.{hdr,tif} written by hand; good.ldi from `ldi build`; a one-scene data set."""
        self.fix.mkdir(parents=True)
        src = [str(EXAMPLE / "capture_1.40m.png"),
               "--depth", str(EXAMPLE / "capture_1.40m_depth.exr"),
               "--labels", str(EXAMPLE / "capture_1.40m_labels.png"),
               "--shift-m", "0", "--size", "64x32", "--inpaint", "diffusion"]
        def make(*step: str) -> None:
            rc, out, _ = run_binary([str(self.bin), "-q", *step], self.work, 300, self.mem_limit_gb)
            if rc != 0:
                sys.exit(f"try-bad-inputs: making a fixture failed (exit {rc}): "
                         f"{shlex.join(step)}\n{out}")

        make("adapt", *src, "-o", self.p("pano.png"), "--depth-out", self.p("depth.exr"),
             "--labels-out", self.p("labels.png"))
        make("adapt", *src, "-o", self.p("pano.jpg"))
        make("adapt", *src, "-o", self.p("pano.exr"))
        write_hdr(self.fix / "pano.hdr", 64, 32)
        write_tiff(self.fix / "pano.tif", 64, 32)
        # --labels-out writes the labels at the input's size (1024x512); the cases want them at
        # the panorama's 64x32: two valid classes, one below the horizon and one above.
        header = (self.fix / "labels.png").read_bytes()[16:24]
        if struct.unpack(">II", header) != (64, 32):
            write_png(self.fix / "labels.png", 64, 32, lambda x, y: (1 if y >= 16 else 2,))
        make("ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"), "--labels",
             self.p("labels.png"), "--capture-height-m", "1.4", "--inpaint", "diffusion", "-o",
             self.p("good.ldi"))
        make("synth", "--count", "1", "--size", "64x32", "--shifts", "-0.25,0.25", "-o",
             self.p("data"))

    # -- the cases, one method per class --

    def adapt_args(self, folder: Path, pano: Optional[str] = None, depth: Optional[str] = None,
                   out: str = "out.png", extra: Optional[list] = None) -> list:
        return ["adapt", pano or self.p("pano.png"), "--depth", depth or self.p("depth.exr"),
                "--shift-m", "0.1", "--inpaint", "diffusion", "-o", str(folder / out),
                *(extra or [])]

    def adapt_unshifted(self, folder: Path, extra: list) -> list:
        """adapt_args without the --shift-m 0.1, for cases that give the shift themselves."""
        args = self.adapt_args(folder)
        i = args.index("--shift-m")
        return args[:i] + args[i + 2:] + extra

    def compare_args(self, a: str, b: Optional[str] = None) -> list:
        return ["compare", a, b or self.p("pano.png")]

    def render_args(self, ldi: str, folder: Path, out: str = "out.png",
                    extra: Optional[list] = None) -> list:
        return ["ldi", "render", ldi, "--shift-m", "0.1", "-o", str(folder / out), *(extra or [])]

    def export_args(self, ldi: str, folder: Path) -> list:
        return ["export", ldi, "-o", str(folder / "out.glb")]

    def copy_ldi(self, folder: Path) -> Path:
        dst = folder / "s.ldi"
        shutil.copytree(self.fix / "good.ldi", dst)
        return dst

    def truncated(self) -> None:
        cls = "1 truncated image"
        for fmt in ("png", "jpg", "exr", "hdr", "tif"):
            data = (self.fix / f"pano.{fmt}").read_bytes()
            for label, cut in (("10%", len(data) // 10), ("50%", len(data) // 2),
                               ("90%", len(data) * 9 // 10), ("len-1", len(data) - 1)):
                for use in ("adapt", "compare"):
                    def make(folder, data=data, cut=cut, fmt=fmt, use=use):
                        bad = folder / f"cut.{fmt}"
                        bad.write_bytes(data[:cut])
                        if use == "adapt":
                            return self.adapt_args(folder, pano=str(bad))
                        return self.compare_args(str(bad))
                    self.add(cls, f"{fmt} cut at {label} as {use} input", make)
        data = (self.fix / "depth.exr").read_bytes()
        for label, cut in (("10%", len(data) // 10), ("50%", len(data) // 2),
                           ("90%", len(data) * 9 // 10), ("len-1", len(data) - 1)):
            def make(folder, cut=cut):
                bad = folder / "cut_depth.exr"
                bad.write_bytes(data[:cut])
                return self.adapt_args(folder, depth=str(bad))
            self.add(cls, f"depth exr cut at {label} as --depth", make)

    def corrupted(self) -> None:
        cls = "2 corrupted image"
        for fmt in ("png", "jpg", "exr", "hdr", "tif"):
            data = (self.fix / f"pano.{fmt}").read_bytes()
            start = body_start(fmt, data)
            for seed in range(1, 6):
                def make(folder, data=data, fmt=fmt, seed=seed, start=start):
                    bad = folder / f"flipped.{fmt}"
                    bad.write_bytes(flip_bytes(data, start, seed))
                    return self.adapt_args(folder, pano=str(bad))
                self.add(cls, f"{fmt} body flips seed {seed} as adapt input", make)
        data = (self.fix / "depth.exr").read_bytes()
        for seed in range(1, 4):
            def make(folder, seed=seed):
                bad = folder / "flipped_depth.exr"
                bad.write_bytes(flip_bytes(data, exr_header_end(data), seed))
                return self.adapt_args(folder, depth=str(bad))
            self.add(cls, f"depth exr body flips seed {seed} as --depth", make)

    def huge_headers(self) -> None:
        cls = "3 huge header size"
        png = (self.fix / "pano.png").read_bytes()
        for w, h in ((32768, 16384), (100000, 100000), (0, 0), (0x7FFFFFFF, 0x7FFFFFFF)):
            for use in ("adapt", "compare"):
                def make(folder, w=w, h=h, use=use):
                    bad = folder / "huge.png"
                    bad.write_bytes(patch_png_size(png, w, h))
                    return (self.adapt_args(folder, pano=str(bad)) if use == "adapt"
                            else self.compare_args(str(bad)))
                self.add(cls, f"png IHDR {w}x{h} as {use} input", make)
        for name in ("pano.exr", "depth.exr"):
            data = (self.fix / name).read_bytes()
            for box in ((0, 0, 99999, 49999), (-2**31, -2**31, 2**31 - 1, 2**31 - 1),
                        (10, 10, 0, 0)):
                def make(folder, data=data, box=box, name=name):
                    bad = folder / ("huge_" + name)
                    bad.write_bytes(patch_exr_window(data, box))
                    return (self.adapt_args(folder, pano=str(bad)) if name == "pano.exr"
                            else self.adapt_args(folder, depth=str(bad)))
                self.add(cls, f"{name} dataWindow {box}", make)
        hdr = (self.fix / "pano.hdr").read_bytes()
        for res in (b"-Y 50000 +X 100000", b"-Y 2147483647 +X 2147483647", b"-Y -32 +X 64"):
            def make(folder, res=res):
                bad = folder / "huge.hdr"
                bad.write_bytes(hdr.replace(b"-Y 32 +X 64", res))
                return self.adapt_args(folder, pano=str(bad))
            self.add(cls, f"hdr resolution '{res.decode()}'", make)

        def tiff(folder):
            bad = folder / "huge.tif"
            write_tiff(bad, 64, 32, header_size=(100000, 50000))
            return self.adapt_args(folder, pano=str(bad))
        self.add(cls, "tif IFD 100000x50000", tiff)

    def wrong_kinds(self) -> None:
        cls = "4 wrong kind of file"

        def made(path: Path, create: Callable[[Path], object]) -> Path:
            create(path)
            return path

        def loop(folder: Path) -> Path:
            os.symlink(folder / "loop_b.png", folder / "loop_a.png")
            os.symlink(folder / "loop_a.png", folder / "loop_b.png")
            return folder / "loop_a.png"

        def kinds():
            yield "empty file", lambda f: made(f / "empty.png", lambda p: p.write_bytes(b""))
            yield "text file", lambda f: made(f / "text.png", lambda p: p.write_text("hello\n"))
            yield "directory", lambda f: made(f / "dir.png", Path.mkdir)
            yield "fifo", lambda f: made(f / "fifo.png", os.mkfifo)
            yield "/dev/zero", lambda f: Path("/dev/zero")
            yield "/dev/null", lambda f: Path("/dev/null")
            yield "dangling symlink", lambda f: made(
                f / "dangling.png", lambda p: os.symlink(f / "nowhere.png", p))
            yield "symlink loop", loop
            yield "missing path", lambda f: f / "missing.png"
            yield "no read permission", self.unreadable

        roles = {
            "adapt input": lambda f, x: self.adapt_args(f, pano=x),
            "adapt --depth": lambda f, x: self.adapt_args(f, depth=x),
            "adapt --labels": lambda f, x: self.adapt_args(f, extra=["--labels", x]),
            "compare B": lambda f, x: self.compare_args(self.p("pano.png"), x),
            "compare --mask": lambda f, x: [*self.compare_args(self.p("pano.png")), "--mask", x],
            "ldi render LDI": lambda f, x: self.render_args(x, f),
        }
        for kind, make_path in kinds():
            if kind == "no read permission" and os.geteuid() == 0:
                self.skip(cls, kind, "running as root: permissions do not stop reads")
                continue
            for role, make_args in roles.items():
                def make(folder, make_path=make_path, make_args=make_args):
                    return make_args(folder, str(make_path(folder)))
                self.add(cls, f"{kind} as {role}", make)

    @staticmethod
    def unreadable(folder: Path) -> Path:
        path = folder / "secret.png"
        path.write_bytes(b"\x89PNG")
        path.chmod(0)
        return path

    def absurd_options(self) -> None:
        cls = "5 absurd option value"
        for v in ("0x0", "-5x3", "100000x50000", "20000x10000", "2147483647x2", "abc", "64x64",
                  "2x1", "64x32x", "1x1"):
            self.add(cls, f"adapt --size={v}",
                     lambda f, v=v: self.adapt_args(f, extra=[f"--size={v}"]))
        for v in ("0x0", "20000x10000", "abc"):
            self.add(cls, f"ldi render --size={v}",
                     lambda f, v=v: self.render_args(self.p("good.ldi"), f, extra=[f"--size={v}"]))
        for v in ("1e308,0,90,32x32", "nan,0,90,32x32", "inf,0,90,32x32", "0,1e308,90,32x32",
                  "0,nan,90,32x32", "0,0,0,32x32", "0,0,180,32x32", "0,0,-90,32x32",
                  "0,0,nan,32x32", "0,0,90,99999x99999", "0,0,90,0x5", "0,0,90", "0,0", "",
                  "0,0,90,32x32,7", "0,0,90,32", "a,b,c,dxe"):
            self.add(cls, f"adapt --perspective='{v}'",
                     lambda f, v=v: self.adapt_args(f, extra=[f"--perspective={v}"]))
        self.add(cls, "ldi render --perspective=0,0,180,32x32",
                 lambda f: self.render_args(self.p("good.ldi"), f,
                                            extra=["--perspective=0,0,180,32x32"]))
        heights = ("nan", "inf", "-inf", "1e308", "-1e308", "-1", "0", "1e-320", "100")
        for v in heights:  # Shifts: every value; heights: the ones a shift does not cover.
            self.add(cls, f"adapt --shift-m={v}",
                     lambda f, v=v: self.adapt_unshifted(f, [f"--shift-m={v}"]))
            self.add(cls, f"ldi render --shift-m={v}", lambda f, v=v: [
                "ldi", "render", self.p("good.ldi"), f"--shift-m={v}", "-o", str(f / "out.png")])
            if v in ("-1e308", "1e-320"):
                continue
            self.add(cls, f"adapt --eye-height-m={v} (capture 1.4)", lambda f, v=v: (
                self.adapt_unshifted(f, ["--capture-height-m=1.4", f"--eye-height-m={v}"])))
            self.add(cls, f"adapt --capture-height-m={v} (eye 1.6)", lambda f, v=v: (
                self.adapt_unshifted(f, [f"--capture-height-m={v}", "--eye-height-m=1.6"])))
        for v in ("nan", "-1", "0", "inf"):
            self.add(cls, f"ldi build --capture-height-m={v}", lambda f, v=v: [
                "ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"),
                "--inpaint", "diffusion", f"--capture-height-m={v}", "-o", str(f / "s.ldi")])
            self.add(cls, f"ldi render --eye-height-m=1.6 --capture-height-m={v}", lambda f, v=v: [
                "ldi", "render", self.p("good.ldi"), "--eye-height-m=1.6",
                f"--capture-height-m={v}", "-o", str(f / "out.png")])
        self.add(cls, "adapt --shift-m and --eye-height-m together", lambda f: self.adapt_args(
            f, extra=["--capture-height-m=1.4", "--eye-height-m=1.6"]))
        self.add(cls, "adapt --eye-height-m without --capture-height-m",
                 lambda f: self.adapt_unshifted(f, ["--eye-height-m=1.6"]))
        for v in ("0", "-1", "10000", "abc", "256"):
            self.add(cls, f"--threads={v}", lambda f, v=v: [f"--threads={v}", *self.adapt_args(f)])
        for v in ("0", "101", "-5", "abc"):
            self.add(cls, f"adapt --jpeg-quality={v}",
                     lambda f, v=v: self.adapt_args(f, out="out.jpg",
                                                    extra=[f"--jpeg-quality={v}"]))
        for v in ("0", "-1", "10", "2047", "2048", "99999999999999"):
            self.add(cls, f"--max-pixels={v}",
                     lambda f, v=v: [f"--max-pixels={v}", *self.adapt_args(f)])
        for opt, values in (("--max-shift-m", ("-1", "nan", "1e308", "0")),
                            ("--edge-disparity-jump", ("-1", "nan")),
                            ("--min-edge-px", ("-1", "2147483647")),
                            ("--max-depth-slope", ("nan", "-1")),
                            ("--depth-scale", ("0", "-1", "nan"))):
            for v in values:
                self.add(cls, f"adapt {opt}={v}", lambda f, opt=opt, v=v: self.adapt_args(
                    f, extra=[f"{opt}={v}"]))
        for v in ("1.9:1.4:0.01", "1.4:1.9:0", "1.4:1.9:-0.1", "0:1000:0.00001", "1.4:1.9",
                  "a:b:c", "nan:1.9:0.1", "1.4:inf:0.1", "-5:-4:0.5", "1.4:1.4:0.1",
                  "1.4:1.9:nan"):
            self.add(cls, f"ldi render --sweep={v}", lambda f, v=v: [
                "ldi", "render", self.p("good.ldi"), f"--sweep={v}", "-o", str(f / "views")])
        self.add(cls, "ldi render --sweep --format=gif", lambda f: [
            "ldi", "render", self.p("good.ldi"), "--sweep=1.4:1.5:0.1", "--format=gif", "-o",
            str(f / "views")])
        for v in ("-1", "0"):
            self.add(cls, f"synth --count={v}", lambda f, v=v: [
                "synth", f"--count={v}", "--size=16x8", "-o", str(f / "data")])
        # Ten million scenes is a valid request that runs for days: 10 s tell whether it is
        # refused up front, and keep the files it writes meanwhile to a few tens of thousands.
        self.add(cls, "synth --count=10000000", lambda f: [
            "synth", "--count=10000000", "--size=16x8", "-o", str(f / "data")],
            timeout=min(self.timeout, 10))
        for extra in (["--size=0x0"], ["--size=64x64"], ["--aa=0"], ["--aa=5"], ["--ao-rays=-1"],
                      ["--shifts=nan"], ["--shifts=,"], ["--shifts=1e308"], ["--seed=-1"],
                      ["--family=bogus"]):
            self.add(cls, "synth " + " ".join(extra), lambda f, extra=extra: [
                "synth", "--count=1", "--size=16x8", *extra, "-o", str(f / "data")])
        for extra in (["--max-scenes=-1"], ["--ppd=0"], ["--ppd=nan"], ["--shift-m=nan"],
                      ["--shift-m=0.33"], ["--methods=bogus"], ["--methods=,"]):
            self.add(cls, "eval " + " ".join(extra), lambda f, extra=extra: [
                "eval", self.p("data"), "--methods=identity", *extra, "-o", str(f / "report")])
        for extra in (["--simplify-deg=-1"], ["--simplify-deg=nan"], ["--max-block-deg=-1"],
                      ["--sky-radius-m=0"], ["--sky-radius-m=inf"], ["--capture-height-m=-1"]):
            self.add(cls, "export " + " ".join(extra), lambda f, extra=extra: [
                *self.export_args(self.p("good.ldi"), f), *extra])
        for extra in (["--port=-1"], ["--port=99999"], ["--host=999.1.1.1"],
                      ["--viewer=/nonexistent"]):
            self.add(cls, "serve " + " ".join(extra), lambda f, extra=extra: [
                "serve", str(f), *extra], timeout=min(self.timeout, 15))

    def tampered_manifests(self) -> None:
        cls = "6 LDI manifest tampered"

        def edit(change: Callable[[dict], object]):
            """make_args for `ldi render` of a copy whose manifest change() edits (a dict in
            place, or returns the new manifest text)."""
            def make(folder, command="render"):
                ldi = self.copy_ldi(folder)
                path = ldi / "manifest.json"
                manifest = json.loads(path.read_text())
                text = change(manifest)
                path.write_text(text if isinstance(text, str) else json.dumps(manifest, indent=2))
                return (self.render_args(str(ldi), folder) if command == "render"
                        else self.export_args(str(ldi), folder))
            return make

        def layer0(key, value):
            return lambda m: m["layers"][0].__setitem__(key, value)

        def set_field(key, value):
            return lambda m: m.__setitem__(key, value)

        def drop(key):
            return lambda m: m.pop(key)

        changes = {
            "color = /etc/passwd": layer0("color", "/etc/passwd"),
            "depth = ../x": layer0("depth", "../x"),
            "labels = ../s.ldi/layer0_labels.png": layer0("labels", "../s.ldi/layer0_labels.png"),
            "links = sub/x": layer0("links", "sub/x"),
            "matte = ''": layer0("matte", ""),
            "color = 123": layer0("color", 123),
            "color = '.'": layer0("color", "."),
            "version 1.5": set_field("version", 1.5),
            "version '1'": set_field("version", "1"),
            "version 2": set_field("version", 2),
            "version missing": drop("version"),
            "capture_height_m -1": set_field("capture_height_m", -1),
            "capture_height_m '1.4'": set_field("capture_height_m", "1.4"),
            "capture_height_m 0": set_field("capture_height_m", 0),
            "capture_height_m 1e999": lambda m: re.sub(
                r'"capture_height_m": [^,}]+', '"capture_height_m": 1e999', json.dumps(m)),
            "max_shift_m NaN": lambda m: re.sub(
                r'"max_shift_m": [^,}]+', '"max_shift_m": NaN', json.dumps(m)),
            "format missing": drop("format"),
            "format other": set_field("format", "other"),
            "width missing": drop("width"),
            "layers missing": drop("layers"),
            "encoding missing": drop("encoding"),
            "encoding rgb": set_field("encoding", "rgb"),
            "not JSON": lambda m: "this is { not json",
            "empty manifest": lambda m: "",
            "JSON array": lambda m: "[1, 2, 3]",
            "JSON null": lambda m: "null",
            "width/height 200000x100000": lambda m: m.update(width=200000, height=100000),
            "width/height 2^40 x 2^39": lambda m: m.update(width=2**40, height=2**39),
            "width/height 128x64 (files 64x32)": lambda m: m.update(width=128, height=64),
            "width/height 64x64": lambda m: m.update(width=64, height=64),
            "width/height -64x-32": lambda m: m.update(width=-64, height=-32),
            "width 64.5": lambda m: m.update(width=64.5),
            "0 layers": lambda m: m.update(layers=[]),
            "300 layers": lambda m: m.update(layers=[m["layers"][0]] * 300),
            "layers = [\"x\"]": lambda m: m.update(layers=["x"]),
            "layers = {}": lambda m: m.update(layers={}),
            "layer 0 listed twice": lambda m: m.update(layers=[m["layers"][0]] * 2),
            "num_samples wrong": set_field("num_samples", 7),
        }
        export_too = {"color = /etc/passwd", "depth = ../x", "version 2", "not JSON", "JSON array",
                      "width/height 200000x100000", "0 layers", "300 layers",
                      "capture_height_m -1", "width/height 128x64 (files 64x32)"}
        for name, change in changes.items():
            self.add(cls, f"{name} (render)", edit(change))
            if name in export_too:
                self.add(cls, f"{name} (export)",
                         lambda f, change=change: edit(change)(f, "export"))

        def replace_manifest(how: str):
            def make(folder):
                ldi = self.copy_ldi(folder)
                path = ldi / "manifest.json"
                path.unlink()
                if how == "fifo":
                    os.mkfifo(path)
                elif how == "directory":
                    path.mkdir()
                elif how == "10 MB":
                    path.write_text(json.dumps(json.loads((self.fix / "good.ldi" / "manifest.json")
                                                          .read_text())) + " " * 10_000_000)
                elif how == "symlink to /dev/zero":
                    os.symlink("/dev/zero", path)
                return self.render_args(str(ldi), folder)
            return make

        for how in ("fifo", "directory", "10 MB", "symlink to /dev/zero", "missing"):
            self.add(cls, f"manifest.json {how}", replace_manifest(how))

    def tampered_layers(self) -> None:
        cls = "7 LDI layer file tampered"

        def layer(file: str, how: Callable[[Path], None]):
            def make(folder):
                ldi = self.copy_ldi(folder)
                how(ldi / file)
                return self.render_args(str(ldi), folder)
            return make

        def cut(fraction):
            return lambda p: p.write_bytes(p.read_bytes()[:int(len(p.read_bytes()) * fraction)])

        def replace_with(kind):
            def how(p):
                p.unlink()
                if kind == "fifo":
                    os.mkfifo(p)
                elif kind == "/dev/zero":
                    os.symlink("/dev/zero", p)
                elif kind == "directory":
                    p.mkdir()
            return how

        def depth_exr(value):
            return lambda p: write_exr(p, 64, 32, {"Y": lambda x, y: value})

        def grey_png(value, width=64, height=32):
            return lambda p: write_png(p, width, height, lambda x, y: (value,))

        def cut_last_byte(p):
            p.write_bytes(p.read_bytes()[:-1])

        w, h = 64, 32
        cases = {
            "layer0_color.exr cut at 50%": ("layer0_color.exr", cut(0.5)),
            "layer0_depth.exr cut at 90%": ("layer0_depth.exr", cut(0.9)),
            "layer0_labels.png cut at 50%": ("layer0_labels.png", cut(0.5)),
            "layer0_links.png cut to len-1": ("layer0_links.png", cut_last_byte),
            "layer0_labels.png 32x16": ("layer0_labels.png", grey_png(2, 32, 16)),
            "layer0_links.png grey (wrong type)": ("layer0_links.png", grey_png(0)),
            "layer0_matte.png RGBA (wrong type)": ("layer0_matte.png", lambda p: write_png(
                p, w, h, lambda x, y: (0, 255, 255, 255), color_type=6)),
            "layer0_depth.exr a FIFO": ("layer0_depth.exr", replace_with("fifo")),
            "layer0_depth.exr -> /dev/zero": ("layer0_depth.exr", replace_with("/dev/zero")),
            "layer0_depth.exr a directory": ("layer0_depth.exr", replace_with("directory")),
            "layer0_depth.exr missing": ("layer0_depth.exr", replace_with("missing")),
            "layer0_depth.exr all 2.0 (control: hand-written EXR)":
                ("layer0_depth.exr", depth_exr(2.0)),
            "layer0_depth.exr all -1": ("layer0_depth.exr", depth_exr(-1.0)),
            "layer0_depth.exr all NaN": ("layer0_depth.exr", depth_exr(float("nan"))),
            "layer0_depth.exr all +inf": ("layer0_depth.exr", depth_exr(float("inf"))),
            "layer0_depth.exr all 1e-30": ("layer0_depth.exr", depth_exr(1e-30)),
            "layer0_color.exr +inf": ("layer0_color.exr", lambda p: write_exr(
                p, w, h, {c: (lambda x, y: float("inf")) for c in "BGR"})),
            "layer0_labels.png all 200": ("layer0_labels.png", grey_png(200)),
            "layer0_links.png all 9 (missing layer)": ("layer0_links.png", lambda p: write_png(
                p, w, h, lambda x, y: (9, 9, 9, 9), color_type=6)),
            "layer0_links.png all 0 (no links)": ("layer0_links.png", lambda p: write_png(
                p, w, h, lambda x, y: (0, 0, 0, 0), color_type=6)),
        }
        for name, (file, how) in cases.items():
            self.add(cls, name, layer(file, how))
        self.add(cls, "layer0_depth.exr all -1 (export)", lambda f: (
            depth_exr(-1.0)(self.copy_ldi(f) / "layer0_depth.exr"),
            self.export_args(str(f / "s.ldi"), f))[1])

    def output_hazards(self) -> None:
        cls = "8 output hazard"

        def own_copy(folder: Path, name: str) -> str:
            shutil.copy(self.fix / name, folder / name)
            return str(folder / name)

        self.add(cls, "adapt -o = input", lambda f: self.adapt_args(
            f, pano=own_copy(f, "pano.png"), out="pano.png"))
        self.add(cls, "adapt --depth-out = --depth", lambda f: self.adapt_args(
            f, depth=own_copy(f, "depth.exr"), extra=["--depth-out", str(f / "depth.exr")]))
        self.add(cls, "adapt --labels-out = --labels", lambda f: self.adapt_args(
            f, extra=["--labels", own_copy(f, "labels.png"),
                      "--labels-out", str(f / "labels.png")]))
        self.add(cls, "adapt --hole-mask-out = -o", lambda f: self.adapt_args(
            f, extra=["--hole-mask-out", str(f / "out.png")]))
        self.add(cls, "adapt -o out.gif (unsupported)", lambda f: self.adapt_args(f, out="out.gif"))
        self.add(cls, "adapt -o without extension", lambda f: self.adapt_args(f, out="out"))
        self.add(cls, "ldi render -o LDI/layer0_labels.png", lambda f: self.render_args(
            str(self.copy_ldi(f)), f, out="s.ldi/layer0_labels.png"))
        self.add(cls, "ldi render -o LDI/new.png", lambda f: self.render_args(
            str(self.copy_ldi(f)), f, out="s.ldi/new.png"))
        self.add(cls, "ldi render --sweep -o LDI", lambda f: [
            "ldi", "render", str(self.copy_ldi(f)), "--sweep=1.4:1.5:0.1", "-o", str(f / "s.ldi")])
        self.add(cls, "ldi render --sweep -o an existing file", lambda f: (
            (f / "views").write_text("mine\n"),
            ["ldi", "render", self.p("good.ldi"), "--sweep=1.4:1.5:0.1", "-o",
             str(f / "views")])[1])
        self.add(cls, "export -o LDI/x.glb", lambda f: [
            "export", str(self.copy_ldi(f)), "-o", str(f / "s.ldi" / "x.glb")])
        self.add(cls, "ldi build -o its own LDI's folder as input", lambda f: [
            "ldi", "build", str(self.copy_ldi(f) / "layer0_labels.png"), "--depth",
            str(f / "s.ldi" / "layer0_depth.exr"), "--inpaint", "diffusion", "-o",
            str(f / "s.ldi")])

        def fifo_out(folder):
            os.mkfifo(folder / "out.png")
            return self.adapt_args(folder), {
                "may_change": [folder / "out.png"],
                "note": lambda: f"out.png is now a {kind_of(folder / 'out.png')}"}
        self.add(cls, "adapt -o a FIFO", fifo_out)

        def dir_out(folder):
            (folder / "out.png").mkdir()
            (folder / "out.png" / "keep.txt").write_text("mine\n")
            return self.adapt_args(folder)
        self.add(cls, "adapt -o an existing directory", dir_out)
        self.add(cls, "adapt -o in a missing folder",
                 lambda f: self.adapt_args(f, out="no/such/out.png"))
        self.add(cls, "adapt -o under a regular file", lambda f: (
            (f / "file").write_text("x"), self.adapt_args(f, out="file/out.png"))[1])

        def foreign_folder(folder):
            app = folder / "webapp"
            app.mkdir()
            (app / "manifest.json").write_text('{"name": "web app"}\n')
            (app / "index.html").write_text("<html>mine</html>\n")
            (app / "sub").mkdir()
            (app / "sub" / "data.bin").write_bytes(b"\0\1\2")
            return app
        self.add(cls, "ldi build -o a non-LDI folder with manifest.json", lambda f: [
            "ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"), "--inpaint",
            "diffusion", "-o", str(foreign_folder(f))])
        self.add(cls, "adapt --ldi-out a non-LDI folder with manifest.json",
                 lambda f: self.adapt_args(f, extra=["--ldi-out", str(foreign_folder(f))]))

        def ldi_with_extra(folder):
            ldi = self.copy_ldi(folder)
            (ldi / "notes.txt").write_text("mine\n")
            return ["ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"),
                    "--inpaint", "diffusion", "-o", str(ldi)]
        self.add(cls, "ldi build -o an LDI holding a user's file", ldi_with_extra)
        self.add(cls, "ldi build -o an existing regular file", lambda f: (
            (f / "s.ldi").write_text("mine\n"),
            ["ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"), "--inpaint",
             "diffusion", "-o", str(f / "s.ldi")])[1])

        def link_out(folder):
            target = folder / "target.png"
            target.write_bytes(b"user's file\n")
            os.symlink(target, folder / "link.png")

            def note():
                link = folder / "link.png"
                survived = ("link survived" if link.is_symlink()
                            else f"link replaced by a {kind_of(link)}")
                changed = target.read_bytes() != b"user's file\n"
                return f"{survived}; target {'overwritten' if changed else 'untouched'}"
            return self.adapt_args(folder, out="link.png"), {
                "may_change": [folder / "link.png", target], "note": note}
        self.add(cls, "adapt -o a symlink to a file (exit 0 expected)", link_out)
        self.add(cls, "estimate -o not .exr", lambda f: [
            "estimate", self.p("pano.png"), "-o", str(f / "depth.png")])
        self.add(cls, "estimate -o = input", lambda f: [
            "estimate", own_copy(f, "depth.exr"), "-o", str(f / "depth.exr")])

    def labels(self) -> None:
        cls = "9 labels"
        w, h = 64, 32
        variants = {
            "value 200": lambda p: write_png(p, w, h, lambda x, y: (200,)),
            "value 255": lambda p: write_png(p, w, h, lambda x, y: (255,)),
            "16-bit grey": lambda p: write_png(p, w, h, lambda x, y: (2,), bit_depth=16),
            "RGB not grey": lambda p: write_png(p, w, h, lambda x, y: (1, 2, 3), color_type=2),
            "RGB grey": lambda p: write_png(p, w, h, lambda x, y: (2, 2, 2), color_type=2),
            "128x64 (another 2:1 size; warning, exit 0 expected)":
                lambda p: write_png(p, 128, 64, lambda x, y: (1 if y >= 32 else 2,)),
            "64x48 (not 2:1)": lambda p: write_png(p, 64, 48, lambda x, y: (2,)),
            "1x1": lambda p: write_png(p, 1, 1, lambda x, y: (2,)),
            "cut at 50%": lambda p: p.write_bytes((self.fix / "labels.png").read_bytes()[
                :len((self.fix / "labels.png").read_bytes()) // 2]),
        }
        for name, write in variants.items():
            def make(folder, write=write):
                write(folder / "labels.png")
                return self.adapt_args(folder, extra=["--labels", str(folder / "labels.png")])
            self.add(cls, f"adapt --labels {name}", make)
        for name in ("value 200", "64x48 (not 2:1)"):
            def make(folder, write=variants[name]):
                write(folder / "labels.png")
                return ["ldi", "build", self.p("pano.png"), "--depth", self.p("depth.exr"),
                        "--labels", str(folder / "labels.png"), "--inpaint", "diffusion", "-o",
                        str(folder / "s.ldi")]
            self.add(cls, f"ldi build --labels {name}", make)

    def usage(self) -> None:
        cls = "10 usage error"
        self.add(cls, "no subcommand", lambda f: [])
        self.add(cls, "unknown subcommand", lambda f: ["frobnicate"])
        self.add(cls, "ldi without subcommand", lambda f: ["ldi"])
        self.add(cls, "unknown option", lambda f: self.adapt_args(f, extra=["--frobnicate"]))
        self.add(cls, "adapt without arguments", lambda f: ["adapt"])
        self.add(cls, "adapt without -o", lambda f: ["adapt", self.p("pano.png"), "--depth",
                                                     self.p("depth.exr"), "--shift-m", "0.1"])
        self.add(cls, "adapt without a shift", lambda f: self.adapt_unshifted(f, []))
        self.add(cls, "option missing its value", lambda f: [*self.adapt_args(f), "--size"])
        self.add(cls, "extra positional argument", lambda f: [*self.adapt_args(f), "extra.png"])
        self.add(cls, "compare with one image", lambda f: ["compare", self.p("pano.png")])
        self.add(cls, "compare a b -q (exit 0 expected)", lambda f: [
            "compare", self.p("pano.png"), self.p("pano.jpg"), "-q"])
        self.add(cls, "adapt --method bogus",
                 lambda f: self.adapt_args(f, extra=["--method", "bogus"]))
        self.add(cls, "adapt --inpaint bogus",
                 lambda f: self.adapt_args(f, extra=["--inpaint", "bogus"]))
        self.add(cls, "adapt --depth-units furlong", lambda f: self.adapt_args(
            f, extra=["--depth-units", "furlong"]))
        self.add(cls, "ldi render with no shift", lambda f: [
            "ldi", "render", self.p("good.ldi"), "-o", str(f / "o.png")])
        self.add(cls, "compare of different sizes", lambda f: [
            "compare", self.p("pano.png"), str(EXAMPLE / "truth_1.65m.png")])
        self.add(cls, "serve a missing folder", lambda f: ["serve", str(f / "missing")],
                 timeout=min(self.timeout, 15))
        self.add(cls, "eval a missing data set",
                 lambda f: ["eval", str(f / "missing"), "-o", str(f / "r")])
        self.add(cls, "eval an empty folder", lambda f: (
            (f / "empty").mkdir(), ["eval", str(f / "empty"), "-o", str(f / "r")])[1])

    def external_eval(self) -> None:
        cls = "11 external eval data"
        w, h = 64, 32

        def const_exr(value, width=w, height=h):
            return lambda p: write_exr(p, width, height, {"Y": lambda x, y: value})

        def codes_png(code, width=w, height=h, bit_depth=16):
            return lambda p: write_png(p, width, height, lambda x, y: (code,),
                                       bit_depth=bit_depth)

        def cut(name, fraction=0.5):
            data = (self.fix / name).read_bytes()
            return lambda p: p.write_bytes(data[:int(len(data) * fraction)])

        def data_dir(folder: Path, files: dict) -> Path:
            """folder/in holding files: name -> a fixture to copy (str) or a writer(path)."""
            d = folder / "in"
            d.mkdir()
            for name, src in files.items():
                if isinstance(src, str):
                    shutil.copy(self.fix / src, d / name)
                else:
                    src(d / name)
            return d

        good_depth = {"a_rgb.png": "pano.png", "a_depth.exr": "depth.exr"}
        good_pair = {"a_top.png": "pano.png", "a_bottom.jpg": "pano.jpg"}

        def depth_case(name, files=None, extra=None, out=None):
            def make(folder):
                d = data_dir(folder, good_depth if files is None else files)
                o = out(folder, d) if out else str(folder / "report")
                return ["eval", "depth", str(d), "-o", o, *(extra or [])]
            self.add(cls, f"depth: {name}", make)

        def pairs_case(name, files=None, extra=None, out=None):
            def make(folder):
                d = data_dir(folder, good_pair if files is None else files)
                o = out(folder, d) if out else str(folder / "report")
                fast = [] if any("--max-row-shift" in a for a in extra or []) else [
                    "--max-row-shift", "2"]
                return ["eval", "pairs", str(d), "-o", o, *fast, *(extra or [])]
            self.add(cls, f"pairs: {name}", make)

        def text(p):
            p.write_text("not an image\n")

        def existing_file(folder, d):
            (folder / "report").write_text("mine\n")
            return str(folder / "report")

        def link_to_input(folder, d):
            os.symlink(d, folder / "report")
            return str(folder / "report")

        outputs = {
            "-o = DIR": lambda folder, d: str(d),
            "-o inside DIR": lambda folder, d: str(d / "report"),
            "-o an existing file": existing_file,
            "-o a symlink to DIR": link_to_input,
            "-o below a file": lambda folder, d: (text(folder / "file"),
                                                  str(folder / "file" / "report"))[1],
        }
        for mode, case in (("depth", depth_case), ("pairs", pairs_case)):
            self.add(cls, f"{mode}: DIR missing", lambda f, mode=mode: [
                "eval", mode, str(f / "missing"), "-o", str(f / "report")])
            case("DIR empty", {})
            case("DIR holds only SOURCES.md", {"SOURCES.md": text})
            self.add(cls, f"{mode}: DIR is a file", lambda f, mode=mode: (
                text(f / "file"), ["eval", mode, str(f / "file"), "-o", str(f / "report")])[1])
            for name, out in outputs.items():
                case(name, out=out)
            first = "a_rgb.png" if mode == "depth" else "a_top.png"
            case("-o = an input file", out=lambda folder, d, first=first: str(d / first))
            case("--weights missing file", extra=["--weights", "/nonexistent/depth_net.pt"])
            case("--weights a PNG", extra=["--weights", self.p("pano.png")])
            case("--weights a folder", extra=["--weights", str(self.fix)])
            case("eval DATASET option --methods", extra=["--methods", "identity"])

        # eval depth: the folder's files.
        depth_case("rgb without depth", {"a_rgb.png": "pano.png"})
        depth_case("depth without rgb", {"a_depth.exr": "depth.exr"})
        depth_case("two depth maps", {**good_depth, "a_depth_mm.png": codes_png(2000)})
        depth_case("depth 64x64 (another aspect)", {"a_rgb.png": "pano.png",
                                                   "a_depth.exr": const_exr(2.0, 64, 64)})
        depth_case("depth 128x64 (another size; exit 0 expected)", {
            "a_rgb.png": "pano.png", "a_depth.exr": const_exr(2.0, 128, 64)})
        depth_case("depth exr cut at 50%", {"a_rgb.png": "pano.png",
                                           "a_depth.exr": cut("depth.exr")})
        depth_case("depth exr cut at len-1", {
            "a_rgb.png": "pano.png", "a_depth.exr": lambda p: p.write_bytes(
                (self.fix / "depth.exr").read_bytes()[:-1])})
        depth_case("depth exr body flips", {
            "a_rgb.png": "pano.png", "a_depth.exr": lambda p: p.write_bytes(flip_bytes(
                (self.fix / "depth.exr").read_bytes(),
                exr_header_end((self.fix / "depth.exr").read_bytes()), 1))})
        depth_case("depth a text file", {"a_rgb.png": "pano.png", "a_depth.exr": text})
        for label, value in (("0", 0.0), ("NaN", float("nan")), ("-2", -2.0),
                             ("+inf", float("inf")), ("1e10 (>= --max-depth)", 1e10)):
            depth_case(f"depth all {label}", {"a_rgb.png": "pano.png",
                                              "a_depth.exr": const_exr(value)})
        depth_case("16-bit png without units", {"a_rgb.png": "pano.png",
                                                "a_depth.png": codes_png(2000)})
        depth_case("16-bit png 65535 --units stanford (all invalid)", {
            "a_rgb.png": "pano.png", "a_depth.png": codes_png(65535)}, ["--units", "stanford"])
        depth_case("16-bit png 0 _mm (all invalid)", {"a_rgb.png": "pano.png",
                                                     "a_depth_mm.png": codes_png(0)})
        depth_case("16-bit mm codes --units matterport (wrong units; exit 0 expected)", {
            "a_rgb.png": "pano.png", "a_depth_mm.png": codes_png(2000)}, ["--units", "matterport"])
        depth_case("8-bit png _mm", {"a_rgb.png": "pano.png",
                                     "a_depth_mm.png": codes_png(20, bit_depth=8)})
        depth_case("8-bit png _relative (exit 0 expected)", {
            "a_rgb.png": "pano.png", "a_depth_relative.png": lambda p: write_png(
                p, w, h, lambda x, y: (10 + y,))})
        for suffix in ("cm", "m", "MM", ""):
            depth_case(f"unknown units suffix '_depth_{suffix}'", {
                "a_rgb.png": "pano.png", f"a_depth_{suffix}.png": codes_png(2000)})
        relative = {"a_rgb.png": "pano.png",
                    "a_depth_relative.png": lambda p: write_png(
                        p, w, h, lambda x, y: (100 + 10 * y,), bit_depth=16)}
        depth_case("relative --capture-height-m a=1.4", relative, ["--capture-height-m", "a=1.4"])
        depth_case("relative only, --capture-height-m 1.4", relative,
                   ["--capture-height-m", "1.4"])
        depth_case("relative and metric, --capture-height-m 1.4 (exit 0 expected)", {
            **good_depth, "b_rgb.png": "pano.png",
            "b_depth_relative.png": relative["a_depth_relative.png"]},
            ["--capture-height-m", "1.4"])
        depth_case("relative --units mm (exit 0 expected)", relative, ["--units", "mm"])
        depth_case("relative --max-depth 5 (exit 0 expected)", relative, ["--max-depth", "5"])
        depth_case("rgb 64x48 (not 2:1)", {
            "a_rgb.png": lambda p: write_png(p, 64, 48, lambda x, y: (x * 4, y * 5, 128),
                                             color_type=2),
            "a_depth.exr": const_exr(2.0, 64, 48)})
        depth_case("rgb cut at 50%", {"a_rgb.png": cut("pano.png"), "a_depth.exr": "depth.exr"})
        depth_case("rgb a text file", {"a_rgb.png": text, "a_depth.exr": "depth.exr"})
        depth_case("rgb and depth 2x1 (exit 0 expected)", {
            "a_rgb.png": lambda p: write_png(p, 2, 1, lambda x, y: (200, 100, 50), color_type=2),
            "a_depth.exr": const_exr(2.0, 2, 1)})
        # eval depth: options.
        for v in ("bogus", "m", ""):
            depth_case(f"--units '{v}'", extra=[f"--units={v}"])
        for v in ("0", "-1", "nan", "inf", "1e-320"):
            depth_case(f"--max-depth={v}", extra=[f"--max-depth={v}"])
        for v in ("x=", "=1.4", "a=nan", "a=-1", "a=0", "a=1e308", "zzz=1.4", "nan", "-1",
                  "abc", "a=1.4=1.5", "a:1.4", ""):
            depth_case(f"--capture-height-m '{v}'", extra=["--capture-height-m", v])
        depth_case("--capture-height-m 1.4 1.5", extra=["--capture-height-m", "1.4", "1.5"])
        depth_case("--capture-height-m 1.4 twice", extra=["--capture-height-m", "1.4",
                                                         "--capture-height-m", "1.5"])
        depth_case("--capture-height-m a=1.4 twice", extra=["--capture-height-m", "a=1.4",
                                                           "--capture-height-m", "a=1.5"])
        depth_case("--capture-height-m without a value", extra=["--capture-height-m"])

        # eval pairs: the folder's files.
        pairs_case("top without bottom", {"a_top.png": "pano.png"})
        pairs_case("bottom without top", {"a_bottom.jpg": "pano.jpg"})
        pairs_case("two top images", {**good_pair, "a_top.jpg": "pano.jpg"})
        pairs_case("bottom 32x16 (other size)", {
            "a_top.png": "pano.png",
            "a_bottom.png": lambda p: write_png(p, 32, 16, lambda x, y: (90, 90, 90),
                                                color_type=2)})
        pairs_case("top and bottom 64x48 (not 2:1)", {
            name: lambda p: write_png(p, 64, 48, lambda x, y: (x * 4, y * 5, 128), color_type=2)
            for name in ("a_top.png", "a_bottom.png")})
        pairs_case("bottom cut at 50%", {"a_top.png": "pano.png", "a_bottom.jpg": cut("pano.jpg")})
        pairs_case("bottom cut at 90%", {"a_top.png": "pano.png",
                                         "a_bottom.png": cut("pano.png", 0.9)})
        pairs_case("top cut at 50%", {"a_top.png": cut("pano.png"), "a_bottom.jpg": "pano.jpg"})
        pairs_case("bottom a text file", {"a_top.png": "pano.png", "a_bottom.png": text})
        pairs_case("bottom grey (exit 0 expected)", {
            "a_top.png": "pano.png", "a_bottom.png": lambda p: write_png(
                p, w, h, lambda x, y: (4 * y,))})
        pairs_case("top and bottom 2x1", {
            name: lambda p: write_png(p, 2, 1, lambda x, y: (200, 100, 50), color_type=2)
            for name in ("a_top.png", "a_bottom.png")})
        pairs_case("top and bottom 4x2 (smallest; exit 0 expected)", {
            name: lambda p: write_png(p, 4, 2, lambda x, y: (200, 100 + 9 * x, 50), color_type=2)
            for name in ("a_top.png", "a_bottom.png")})
        # eval pairs: options.
        for v in ("nan", "inf", "1e308", "-1e308", "50"):
            pairs_case(f"--shift-m={v}", extra=[f"--shift-m={v}"])
        for v, note in (("-1", ""), ("abc", ""), ("100000", " (exit 0 expected)")):
            pairs_case(f"--max-row-shift={v}{note}", extra=[f"--max-row-shift={v}"])
        for v in ("nan", "-1", "0", "inf", "abc"):
            pairs_case(f"--capture-height-m={v}", extra=[f"--capture-height-m={v}"])

    # -- running --

    def run_case(self, case: Case) -> Result:
        argv = [str(self.bin), *case.args]
        before = snapshot(case.folder)
        fixtures_before = self.fixture_snapshot
        temps_before = temp_names(self.work)
        rc, output, seconds = run_binary(argv, self.work, case.timeout or self.timeout,
                                         self.mem_limit_gb)
        outcome = classify(rc, output)
        after = snapshot(case.folder)
        may_change = {str(p.relative_to(case.folder)) for p in case.may_change}
        modified = [f"{case.folder.name}/{k}" for k, v in before.items()
                    if k not in may_change and after.get(k, ("missing",)) != v and k != "."]
        # The case folder's own entry changes when files are added; its type and mode must not.
        if after["."] != before["."]:
            modified.append(case.folder.name)
        fixtures_after = snapshot(self.fix)
        if fixtures_after != fixtures_before:
            modified += [f"fix/{k}" for k in set(fixtures_before) | set(fixtures_after)
                         if fixtures_before.get(k) != fixtures_after.get(k)]
            self.fixture_snapshot = fixtures_after
        # What a failed run left is a partial output; a run we killed (hang) cannot clean up, so
        # its leftovers are only noted.
        left = sorted(temp_names(self.work) - temps_before)
        if rc != 0:
            left += sorted(f"{case.folder.name}/{k}" for k in after
                           if k not in before and not any(m in k for m in TEMP_MARKERS))
        partial = left if rc is not None else []
        notes = f"killed; it had left {len(left)} new entries" if rc is None and left else ""
        if case.note:
            try:
                notes = case.note()
            except Exception as e:
                notes = f"note failed: {e!r}"
        if rc == 0 and not notes:
            new = sorted(k for k in after if k not in before)
            listed = ", ".join(new[:6]) + (" ..." if len(new) > 6 else "")
            notes = "wrote " + (listed if new else "nothing")
        return Result(case.cls, case.name, shlex.join([str(self.shown_bin), *case.args]), outcome,
                      rc, seconds, output, partial, modified, notes)

    def run_all(self, only: Optional[str]) -> list:
        self.fixture_snapshot = snapshot(self.fix)
        results = []
        selected = [c for c in self.cases
                    if not only or re.search(only, f"{c.cls} {c.name}", re.IGNORECASE)]
        for i, case in enumerate(selected, 1):
            try:
                r = self.run_case(case)
            except Exception as e:  # Never let one case stop the survey.
                r = Result(case.cls, case.name, shlex.join([str(self.shown_bin), *case.args]),
                           "crash", None, 0.0, f"survey error: {e!r}",
                           notes="the script failed here")
            results.append(r)
            print(f"[{i}/{len(selected)}] {r.outcome:10s} {case.cls}: {case.name}", file=sys.stderr)
        return results


# ----------------------------------------------------------------------------------------------
# Report.
# ----------------------------------------------------------------------------------------------

def excerpt(output: str, lines: int = 4, width: int = 220) -> list:
    out = [line if len(line) <= width else line[:width] + "..." for line in output.splitlines()]
    if len(out) > lines:
        out = out[:lines] + [f"... ({len(out) - lines} more lines)"]
    return out or ["(no output)"]


def report(results: list, skipped: list, work: Path, kept: bool, timeout: float) -> str:
    def short(text: str) -> str:
        return text.replace(str(work), "W")

    classes = []
    for r in results:
        if r.cls not in classes:
            classes.append(r.cls)
    classes.sort(key=lambda c: int(c.split()[0]))
    rows = ["| bad-input class | cases | clean error | accepted | multi-line | crash | hang | "
            "partial file | input modified |", "|---|---|---|---|---|---|---|---|---|"]
    totals = [0] * 8
    for cls in classes:
        rs = [r for r in results if r.cls == cls]
        counts = [len(rs)] + [sum(r.outcome == o for r in rs) for o in OUTCOMES] + [
            sum(bool(r.partial) for r in rs), sum(bool(r.modified) for r in rs)]
        totals = [a + b for a, b in zip(totals, counts)]
        rows.append(f"| {cls} | " + " | ".join(map(str, counts)) + " |")
    rows.append("| **all** | " + " | ".join(f"**{n}**" for n in totals) + " |")

    lines = ["# eyelevel bad-input survey", "",
             f"W = {work} ({'kept' if kept else 'removed after the run'}); timeout {timeout:g} s.",
             "", *rows, ""]
    script_errors = sum(r.output.startswith("survey error:") for r in results)
    if script_errors:
        lines += [f"{script_errors} case(s) failed inside this script (counted as crash; the "
                  "output says 'survey error').", ""]
    bad = [r for r in results if r.outcome not in ("clean", "accepted") or r.partial or r.modified]
    lines += [f"## Not clean ({len(bad)})", ""]
    for r in bad:
        flags = [r.outcome] + (["partial file"] if r.partial else []) + (
            ["input modified"] if r.modified else [])
        rc = "timeout" if r.rc is None else (f"signal {-r.rc}" if r.rc < 0 else f"exit {r.rc}")
        lines.append(f"- **{', '.join(flags)}** ({rc}, {r.seconds:.1f} s) {r.cls}: {r.name}")
        lines.append(f"  - `{short(r.cmd)}`")
        if r.partial:
            lines.append(f"  - left: {', '.join(r.partial[:8])}")
        if r.modified:
            lines.append(f"  - changed: {', '.join(r.modified[:8])}")
        if r.notes and r.outcome != "accepted":
            lines.append(f"  - note: {short(r.notes)}")
        for line in excerpt(short(r.output)):
            lines.append(f"    > {line}")
    accepted = [r for r in results if r.outcome == "accepted"]
    lines += ["", f"## Accepted (exit 0: judge each) ({len(accepted)})", ""]
    for r in accepted:
        lines.append(f"- {r.cls}: {r.name} ({r.seconds:.1f} s) - {short(r.notes)}")
        lines.append(f"  - `{short(r.cmd)}`")
        output = [line for line in r.output.splitlines() if line.strip()]
        if output:
            lines += [f"    > {line}" for line in excerpt(short(r.output), lines=3)]
    if skipped:
        lines += ["", f"## Skipped ({len(skipped)})", ""]
        lines += [f"- {cls}: {name}: {why}" for cls, name, why in skipped]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default="build/src/eyelevel/tools/eyelevel",
                        help="the eyelevel binary (default: %(default)s)")
    parser.add_argument("--work", help="work folder (default: a fresh temporary one)")
    parser.add_argument("--keep", action="store_true", help="keep the work folder afterwards")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds before a case counts as a hang (default: %(default)s)")
    parser.add_argument("--json", help="also write the raw results to this JSON file")
    parser.add_argument("--only", help="run only cases whose 'class name' matches this regex")
    parser.add_argument("--mem-limit-gb", type=float, default=16.0,
                        help="address-space limit of each run, 0 for none (default: %(default)s)")
    args = parser.parse_args()

    binary = Path(args.bin).resolve()
    if not os.access(binary, os.X_OK):
        sys.exit(f"try-bad-inputs: {binary} is not an executable")
    if args.work:
        work = Path(args.work).resolve()
        work.mkdir(parents=True, exist_ok=True)
        if any(work.iterdir()):
            sys.exit(f"try-bad-inputs: {work} is not empty")
    else:
        work = Path(tempfile.mkdtemp(prefix="eyelevel-survey-"))
    try:
        survey = Survey(binary, work, args.timeout, args.mem_limit_gb)
        survey.make_fixtures()
        for build in (survey.truncated, survey.corrupted, survey.huge_headers, survey.wrong_kinds,
                      survey.absurd_options, survey.tampered_manifests, survey.tampered_layers,
                      survey.output_hazards, survey.labels, survey.usage,
                      survey.external_eval):
            build()
        started = time.monotonic()
        results = survey.run_all(args.only)
        print(report(results, survey.skipped, work, args.keep, args.timeout), end="")
        print(f"\n{len(results)} cases in {time.monotonic() - started:.0f} s.")
        if args.json:
            Path(args.json).write_text(json.dumps(
                [r.__dict__ for r in results], indent=2, default=str) + "\n")
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)  # A mode-0 file is removed all the same.
    return 0


if __name__ == "__main__":
    sys.exit(main())
