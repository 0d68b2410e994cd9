#!/usr/bin/env python3
"""Make one contact-sheet PNG from many (equirect) PNG views.

Usage:
  scripts/contact-sheet.py [--cols 4] [--tile 256x128] [--labels] [--max N] -o OUT.png INPUT...

Each INPUT is a PNG file or a directory. A directory that is a synthetic data set (scene folders
holding h+0.00/rgb.png, as `eyelevel synth` writes) contributes every */h+0.00/rgb.png under it,
sorted by name; a scene folder itself contributes its h+0.00/rgb.png (or rgb.png). --max N keeps
only the first N images of the whole expanded list.

Example:
  scripts/contact-sheet.py --cols 4 --tile 256x128 --labels -o docs/photoreal-contact-sheet.png \\
      DATA/0000_home/h+0.00/rgb.png DATA/0001_hall/h+0.00/rgb.png ...
  scripts/contact-sheet.py --max 16 --labels -o /tmp/sheet.png DATA

Each image is area-averaged down to the tile size (nearest-neighbour up where a source is smaller
than the tile), tiles are laid out row-major with a 4-pixel (32,32,32) gutter between tiles and
around the sheet, and the sheet is written as an 8-bit RGB PNG. --labels draws each tile's 1-based
index in its top-left corner (white on black), so that a list can refer to tiles by number; the
index-to-file list is printed on stdout.

Standard library only. Reads non-interlaced PNGs of colour types 0, 2, 3, 4 and 6 at every bit
depth the format allows (16-bit samples keep their high byte; alpha and palette transparency are
composited over black). Interlaced or otherwise unsupported files stop the run with an error
naming the file.
"""

import argparse
import os
import struct
import sys
import time
import zlib
from itertools import accumulate, repeat
from operator import add, floordiv, itemgetter, mul

GUTTER = 4
GUTTER_RGB = (32, 32, 32)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class PNGError(Exception):
    pass


# ----------------------------------------------------------------------------------- decoding

# colour type -> (channels, allowed bit depths)
_COLOUR_TYPES = {
    0: (1, (1, 2, 4, 8, 16)),  # grey
    2: (3, (8, 16)),           # RGB
    3: (1, (1, 2, 4, 8)),      # palette
    4: (2, (8, 16)),           # grey + alpha
    6: (4, (8, 16)),           # RGBA
}

_swar_masks = {}


def _masks(n):
    m = _swar_masks.get(n)
    if m is None:
        m = _swar_masks[n] = (int.from_bytes(b"\x7f" * n, "big"), int.from_bytes(b"\x80" * n, "big"))
    return m


def _add_bytes(x, y):
    """Bytewise (x + y) mod 256 of two equal-length byte strings, done on one big int."""
    n = len(x)
    lo, hi = _masks(n)
    a = int.from_bytes(x, "big")
    b = int.from_bytes(y, "big")
    return (((a & lo) + (b & lo)) ^ ((a ^ b) & hi)).to_bytes(n, "big")


def _sub_bytes(x, y):
    """Bytewise (x - y) mod 256 of two equal-length byte strings, done on one big int."""
    n = len(x)
    lo, hi = _masks(n)
    a = int.from_bytes(x, "big")
    b = int.from_bytes(y, "big")
    return (((a | hi) - (b & lo)) ^ (((a ^ b) & hi) ^ hi)).to_bytes(n, "big")


def _unfilter_sub(raw, bpp):
    if bpp == 1:
        return bytes(map((255).__and__, accumulate(raw)))
    out = bytearray(len(raw))
    for ch in range(bpp):
        out[ch::bpp] = bytes(map((255).__and__, accumulate(raw[ch::bpp])))
    return out


def _unfilter_average(raw, prev, bpp):
    out = bytearray(len(raw))
    for ch in range(bpp):
        res = []
        app = res.append
        a = 0
        for x, b in zip(raw[ch::bpp], prev[ch::bpp]):
            a = (x + ((a + b) >> 1)) & 255
            app(a)
        out[ch::bpp] = bytes(res)
    return out


def _unfilter_paeth(raw, prev, bpp):
    # Per channel, so that the left neighbour `a` is simply the previous result. With p = b - c and
    # q = a - c the Paeth distances are |p|, |q| and |p + q|.
    out = bytearray(len(raw))
    for ch in range(bpp):
        bs = prev[ch::bpp]
        cs = b"\0" + bs[:-1]
        res = []
        app = res.append
        a = 0
        for x, b, c in zip(raw[ch::bpp], bs, cs):
            p = b - c
            q = a - c
            pa = abs(p)
            pb = abs(q)
            pc = abs(p + q)
            if pa <= pb and pa <= pc:
                a = (x + a) & 255
            elif pb <= pc:
                a = (x + b) & 255
            else:
                a = (x + c) & 255
            app(a)
        out[ch::bpp] = bytes(res)
    return out


def _unpack_table(depth, scale):
    """byte -> its 8/depth sub-byte samples, one byte each (scaled to 0-255 for grey)."""
    per = 8 // depth
    mask = (1 << depth) - 1
    mul_ = 255 // mask if scale else 1
    return [bytes(((b >> (8 - depth * (k + 1))) & mask) * mul_ for k in range(per)) for b in range(256)]


def _composite_black(colour, alpha):
    """colour * alpha / 255 for equal-length byte strings (premultiply over black)."""
    return bytes(map(floordiv, map(add, map(mul, colour, alpha), repeat(127)), repeat(255)))


def read_png_rgb(path):
    """Decode a PNG file. Returns (width, height, rows): rows is a list of RGB 8-bit byte strings."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise PNGError(f"{path}: cannot read: {e.strerror or e}") from None
    if data[:8] != PNG_SIGNATURE:
        raise PNGError(f"{path}: not a PNG file")
    pos = 8
    ihdr = None
    palette = None
    trns = None
    idat = []
    seen_iend = False
    while pos + 8 <= len(data):
        length, ctype = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if len(body) != length or pos + 12 + length > len(data):
            raise PNGError(f"{path}: truncated {ctype.decode('latin-1')!r} chunk")
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        if zlib.crc32(body, zlib.crc32(ctype)) != crc:
            raise PNGError(f"{path}: bad CRC in {ctype.decode('latin-1')!r} chunk")
        pos += 12 + length
        if ctype == b"IHDR":
            if length != 13:
                raise PNGError(f"{path}: bad IHDR chunk")
            ihdr = struct.unpack(">IIBBBBB", body)
        elif ctype == b"PLTE":
            palette = body
        elif ctype == b"tRNS":
            trns = body
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            seen_iend = True
            break
        elif not (ctype[0] & 0x20):
            raise PNGError(f"{path}: unsupported critical chunk {ctype.decode('latin-1')!r}")
    if ihdr is None:
        raise PNGError(f"{path}: no IHDR chunk")
    if not idat:
        raise PNGError(f"{path}: no image data (IDAT)")
    if not seen_iend:
        raise PNGError(f"{path}: truncated file (no IEND chunk)")
    width, height, depth, colour, compression, filter_method, interlace = ihdr
    if interlace:
        raise PNGError(f"{path}: interlaced (Adam7) PNGs are not supported; re-save it non-interlaced")
    if colour not in _COLOUR_TYPES:
        raise PNGError(f"{path}: unsupported PNG colour type {colour}")
    channels, depths = _COLOUR_TYPES[colour]
    if depth not in depths:
        raise PNGError(f"{path}: unsupported bit depth {depth} for colour type {colour}")
    if compression != 0 or filter_method != 0:
        raise PNGError(f"{path}: unsupported compression/filter method {compression}/{filter_method}")
    if width == 0 or height == 0:
        raise PNGError(f"{path}: empty image ({width}x{height})")
    if colour == 3 and palette is None:
        raise PNGError(f"{path}: palette image without a PLTE chunk")
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        raise PNGError(f"{path}: corrupt image data: {e}") from None
    stride = (width * channels * depth + 7) // 8
    bpp = max(1, channels * depth // 8)
    if len(raw) < height * (stride + 1):
        raise PNGError(f"{path}: image data too short ({len(raw)} bytes, need {height * (stride + 1)})")

    if colour == 3:
        pal = [palette[i:i + 3] for i in range(0, len(palette) - len(palette) % 3, 3)]
        if trns:
            for i, a in enumerate(trns[:len(pal)]):
                pal[i] = bytes((v * a + 127) // 255 for v in pal[i])
        pal += [b"\0\0\0"] * (256 - len(pal))
        pal_get = pal.__getitem__

    if depth < 8:
        unpack_get = _unpack_table(depth, colour == 0).__getitem__

    rows = []
    prev = bytes(stride)
    zero = prev
    pos = 0
    for y in range(height):
        ftype = raw[pos]
        line = raw[pos + 1:pos + 1 + stride]
        pos += stride + 1
        if ftype == 0:
            cur = line
        elif ftype == 1:
            cur = _unfilter_sub(line, bpp)
        elif ftype == 2:
            cur = _add_bytes(line, prev)
        elif ftype == 3:
            cur = _unfilter_average(line, prev, bpp)
        elif ftype == 4:
            # With an all-zero row above, Paeth always predicts from the left: it is Sub.
            cur = _unfilter_sub(line, bpp) if prev is zero else _unfilter_paeth(line, prev, bpp)
        else:
            raise PNGError(f"{path}: bad filter type {ftype} on row {y}")
        cur = bytes(cur)
        prev = cur

        # -> 8 bits per sample, one byte each
        s = cur[0::2] if depth == 16 else cur
        if depth < 8:
            s = b"".join(map(unpack_get, s))[:width]
        # -> RGB
        if colour == 2:
            rgb = s
        elif colour == 3:
            rgb = b"".join(map(pal_get, s))
        elif colour == 0 or colour == 4:
            if colour == 4:
                g, alpha = s[0::2], s[1::2]
                if alpha.count(255) != width:
                    g = _composite_black(g, alpha)
            else:
                g = s
            out = bytearray(3 * width)
            out[0::3] = g
            out[1::3] = g
            out[2::3] = g
            rgb = bytes(out)
        else:  # 6
            alpha = s[3::4]
            out = bytearray(3 * width)
            if alpha.count(255) == width:
                out[0::3] = s[0::4]
                out[1::3] = s[1::4]
                out[2::3] = s[2::4]
            else:
                out[0::3] = _composite_black(s[0::4], alpha)
                out[1::3] = _composite_black(s[1::4], alpha)
                out[2::3] = _composite_black(s[2::4], alpha)
            rgb = bytes(out)
        rows.append(rgb)
    return width, height, rows


# ----------------------------------------------------------------------------------- resizing

def _taps(src, dst):
    """Per output index j, the source indices and integer weights that make it.

    Returns (per, uniform, divisor): per[j] is a list of (source index, weight); when uniform is
    true every weight is the same and is left out of the sum (the divisor already allows for it).
    Area average when shrinking (source pixel i covers [i*dst, (i+1)*dst), output j covers
    [j*src, (j+1)*src)), nearest neighbour when growing."""
    if src <= dst:
        return [[(min(src - 1, (2 * j + 1) * src // (2 * dst)), 1)] for j in range(dst)], True, 1
    per = []
    for j in range(dst):
        lo, hi = j * src, (j + 1) * src
        per.append([(i, min(hi, (i + 1) * dst) - max(lo, i * dst))
                    for i in range(lo // dst, (hi - 1) // dst + 1)])
    if src % dst == 0:
        return per, True, src // dst
    return per, False, src


def resize_rgb(width, height, rows, tw, th):
    """Area-average (or nearest-upsample) RGB rows to tw x th; returns a list of th byte strings."""
    if (width, height) == (tw, th):
        return list(rows)
    xper, xuni, xdiv = _taps(width, tw)
    yper, yuni, ydiv = _taps(height, th)

    # Horizontal pass: one itemgetter (and weight list) per tap, over channel-expanded indices.
    ntaps = max(len(p) for p in xper)
    xgetters = []
    for t in range(ntaps):
        idx = []
        wts = []
        for p in xper:
            i, w = p[t] if t < len(p) else (p[0][0], 0)
            idx += (3 * i, 3 * i + 1, 3 * i + 2)
            wts += (w, w, w)
        xgetters.append((itemgetter(*idx), None if xuni else wts))

    cache = {}

    def hrow(i):
        r = cache.get(i)
        if r is None:
            src = rows[i]
            acc = None
            for get, wts in xgetters:
                v = get(src)
                if wts is not None:
                    v = map(mul, v, wts)
                acc = v if acc is None else map(add, acc, v)
            r = cache[i] = list(acc)
        return r

    div = xdiv * ydiv
    half = div // 2
    out = []
    for j, contrib in enumerate(yper):
        acc = None
        for i, w in contrib:
            v = hrow(i)
            if not yuni:
                v = map(mul, v, repeat(w))
            acc = v if acc is None else map(add, acc, v)
        if div == 1:
            out.append(bytes(acc))
        else:
            out.append(bytes(map(floordiv, map(add, acc, repeat(half)), repeat(div))))
        # source rows are used in order: those above the current window are done with
        lowest = contrib[0][0]
        for k in [k for k in cache if k < lowest]:
            del cache[k]
    return out


# ----------------------------------------------------------------------------------- labels

_FONT = {  # 3x5 digits, rows top to bottom
    "0": ("111", "101", "101", "101", "111"),
    "1": ("010", "110", "010", "010", "111"),
    "2": ("111", "001", "111", "100", "111"),
    "3": ("111", "001", "111", "001", "111"),
    "4": ("101", "101", "111", "001", "001"),
    "5": ("111", "100", "111", "001", "111"),
    "6": ("111", "100", "111", "101", "111"),
    "7": ("111", "001", "001", "001", "001"),
    "8": ("111", "101", "111", "101", "111"),
    "9": ("111", "101", "111", "001", "111"),
}
_SCALE = 2
_PAD = 2  # black margin around the digits, in sheet pixels


def draw_label(sheet, sheet_w, x0, y0, tw, th, text):
    """Draw `text` (digits) white on a black box at (x0, y0), clipped to the tw x th tile."""
    cw = 3 * _SCALE
    gap = _SCALE
    box_w = 2 * _PAD + len(text) * cw + (len(text) - 1) * gap
    box_h = 2 * _PAD + 5 * _SCALE
    bw = min(box_w, tw)
    bh = min(box_h, th)
    for y in range(bh):
        o = ((y0 + y) * sheet_w + x0) * 3
        sheet[o:o + 3 * bw] = bytes(3 * bw)
    for k, ch in enumerate(text):
        gx = _PAD + k * (cw + gap)
        for fy, bits in enumerate(_FONT[ch]):
            for fx, bit in enumerate(bits):
                if bit != "1":
                    continue
                for sy in range(_SCALE):
                    py = _PAD + fy * _SCALE + sy
                    if py >= bh:
                        continue
                    for sx in range(_SCALE):
                        px = gx + fx * _SCALE + sx
                        if px >= bw:
                            continue
                        o = ((y0 + py) * sheet_w + x0 + px) * 3
                        sheet[o:o + 3] = b"\xff\xff\xff"


# ----------------------------------------------------------------------------------- encoding

def _chunk(ctype, body):
    return struct.pack(">I", len(body)) + ctype + body + struct.pack(">I", zlib.crc32(body, zlib.crc32(ctype)))


def write_png_rgb(path, width, height, pixels):
    """Write an 8-bit RGB PNG from a flat RGB byte buffer; every row uses filter 1 (Sub)."""
    stride = 3 * width
    parts = []
    for y in range(height):
        row = bytes(pixels[y * stride:(y + 1) * stride])
        parts.append(b"\x01")
        parts.append(_sub_bytes(row, b"\0\0\0" + row[:-3]))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    data = (PNG_SIGNATURE + _chunk(b"IHDR", ihdr) + _chunk(b"IDAT", zlib.compress(b"".join(parts), 9))
            + _chunk(b"IEND", b""))
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


# ----------------------------------------------------------------------------------- main

def expand_inputs(args):
    """Files stay; a directory becomes its */h+0.00/rgb.png (or h+0.00/rgb.png, rgb.png)."""
    out = []
    for a in args:
        if not os.path.isdir(a):
            out.append(a)
            continue
        found = sorted(os.path.join(a, e, "h+0.00", "rgb.png") for e in os.listdir(a)
                       if os.path.isfile(os.path.join(a, e, "h+0.00", "rgb.png")))
        if not found:
            for cand in (os.path.join(a, "h+0.00", "rgb.png"), os.path.join(a, "rgb.png")):
                if os.path.isfile(cand):
                    found = [cand]
                    break
        if not found:
            raise PNGError(f"{a}: directory holds no */h+0.00/rgb.png (nor h+0.00/rgb.png, rgb.png)")
        out += found
    return out


def parse_tile(s):
    try:
        w, h = s.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"tile size must be WxH, e.g. 256x128, not {s!r}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"tile size must be positive, not {s!r}")
    return w, h


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Make one contact-sheet PNG from many PNG views (files, or data-set directories "
                    "whose */h+0.00/rgb.png are used, sorted).")
    ap.add_argument("inputs", nargs="+", metavar="INPUT", help="PNG file or data-set directory")
    ap.add_argument("-o", "--output", required=True, help="output PNG path")
    ap.add_argument("--cols", type=int, default=4, help="tiles per row (default 4)")
    ap.add_argument("--tile", type=parse_tile, default=(256, 128), help="tile size WxH (default 256x128)")
    ap.add_argument("--max", type=int, default=None, metavar="N",
                    help="use at most the first N images of the expanded input list")
    ap.add_argument("--labels", action="store_true",
                    help="draw each tile's 1-based index in its top-left corner")
    ap.add_argument("-q", "--quiet", action="store_true", help="do not print the index list and timing")
    a = ap.parse_args(argv)
    if a.cols < 1:
        ap.error("--cols must be at least 1")
    if a.max is not None and a.max < 1:
        ap.error("--max must be at least 1")
    prog = os.path.basename(sys.argv[0]) if argv is None else "contact-sheet.py"

    t0 = time.perf_counter()
    try:
        files = expand_inputs(a.inputs)
        if a.max is not None:
            files = files[:a.max]
        tw, th = a.tile
        n = len(files)
        cols = min(a.cols, n)
        nrows = (n + cols - 1) // cols
        sw = cols * tw + (cols + 1) * GUTTER
        sh = nrows * th + (nrows + 1) * GUTTER
        sheet = bytearray(bytes(GUTTER_RGB) * (sw * sh))
        for k, path in enumerate(files):
            w, h, rows = read_png_rgb(path)
            tile = resize_rgb(w, h, rows, tw, th)
            x0 = GUTTER + (k % cols) * (tw + GUTTER)
            y0 = GUTTER + (k // cols) * (th + GUTTER)
            for y, r in enumerate(tile):
                o = ((y0 + y) * sw + x0) * 3
                sheet[o:o + 3 * tw] = r
            if a.labels:
                draw_label(sheet, sw, x0, y0, tw, th, str(k + 1))
            if not a.quiet:
                print(f"{k + 1}\t{path}\t{w}x{h}", flush=True)
        write_png_rgb(a.output, sw, sh, sheet)
    except PNGError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 1
    if not a.quiet:
        print(f"wrote {a.output}: {sw}x{sh}, {n} tile{'s' if n != 1 else ''} of {tw}x{th} in {cols} column{'s' if cols != 1 else ''}, "
              f"{time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
