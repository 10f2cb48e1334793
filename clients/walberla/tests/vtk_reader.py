"""waLBerla's VTK output as povstream's tests read it, binary (its default: the values' own bytes, base64)
or ASCII (`binary false;`, which prints 6 significant digits: too few to compare with).

    cells(vtu_path)   -> {(i, j, k): {"Density": (v,), "Velocity": (vx, vy, vz), ...}}
    image(vti_path, name, cast=int) -> {(i, j, k): value}

Cells are waLBerla's 0-based global cell indices (dx 1), taken from each unstructured cell's lowest corner.
"""
import base64
import struct
import xml.etree.ElementTree as ET

_TYPES = {"Float32": "f", "Float64": "d", "Int8": "b", "UInt8": "B", "Int16": "h", "UInt16": "H",
          "Int32": "i", "UInt32": "I", "Int64": "q", "UInt64": "Q"}


def _values(array, cast=float):
    if array.get("format") == "binary":
        # One base64 stream: a uint32 byte count, then the little-endian values.
        raw = base64.b64decode("".join(array.text.split()))
        (size,) = struct.unpack_from("<I", raw)
        code = _TYPES[array.get("type")]
        n = size // struct.calcsize(code)
        return [cast(v) for v in struct.unpack_from("<%d%s" % (n, code), raw, 4)]
    return [cast(v) for v in array.text.split()]


def cells(path):
    """Every cell of every piece of a .vtu file: waLBerla writes one piece per block."""
    out = {}
    root = ET.parse(path).getroot()
    for piece in root.iter("Piece"):
        pts = _values(piece.find("Points/DataArray"))
        cellnode = piece.find("Cells")
        arrays = {a.get("Name"): a for a in cellnode.iter("DataArray")}
        conn = _values(arrays["connectivity"], int)
        offsets = _values(arrays["offsets"], int)
        data = {}
        for a in piece.find("CellData").iter("DataArray"):
            data[a.get("Name")] = (int(a.get("NumberOfComponents", "1")), _values(a))
        start = 0
        for c, end in enumerate(offsets):
            corner = [min(pts[3 * p + a] for p in conn[start:end]) for a in range(3)]
            start = end
            key = tuple(int(round(v)) for v in corner)
            out[key] = {name: tuple(vals[n * c:n * c + n]) for name, (n, vals) in data.items()}
    return out


def image(path, name, cast=int):
    """One cell array of a .vti file (one piece per block, x fastest in each piece's extent)."""
    out = {}
    root = ET.parse(path).getroot()
    for piece in root.iter("Piece"):
        x0, x1, y0, y1, z0, z1 = (int(v) for v in piece.get("Extent").split())
        for a in piece.iter("DataArray"):
            if a.get("Name") != name:
                continue
            vals = _values(a, cast)
            n = 0
            for k in range(z0, z1):
                for j in range(y0, y1):
                    for i in range(x0, x1):
                        out[(i, j, k)] = vals[n]
                        n += 1
    return out
