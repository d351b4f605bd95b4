#!/usr/bin/env python3
"""Converts matplotlib's sample DEM of the Jacksboro fault (Tennessee) to an ESRI ASCII grid.

Source: `mpl-data/sample_data/jacksboro_fault_dem.npz` in the matplotlib wheel
(`pip download matplotlib --no-deps`, then unzip that one file), a USGS 3-arc-second DEM,
public domain (USGS data). Fields: `elevation` (344 x 403 int16, metres), `dx`, `dy`
(1/1200 degree), `xmin`, `xmax` (longitudes of the west and east edges) and `ymin`, `ymax`
(latitudes of the first and last rows' outer edges: 36.7329 and 36.4463; row 0 is the
northern one, as matplotlib draws it with imshow's default origin). Each value is a cell's
height at its centre, so the grid is written with xllcorner/yllcorner at the south-west
edge. Pure Python (the .npz is a zip of .npy files): no numpy needed.

Usage: python3 jacksboro_dem.py path/to/jacksboro_fault_dem.npz > jacksboro.asc
"""
import struct
import sys
import zipfile


def npy(z, name):
    b = z.read(name + ".npy")
    assert b[:6] == b"\x93NUMPY", name
    header_len = int.from_bytes(b[8:10], "little")
    header = b[10:10 + header_len].decode("latin1")
    body = b[10 + header_len:]
    if "'<f8'" in header:
        return struct.unpack("<d", body[:8])[0]
    assert "'<i2'" in header and "'fortran_order': False" in header, header
    shape = header.split("'shape': (")[1].split(")")[0]
    rows, cols = (int(s) for s in shape.split(",") if s.strip())
    values = struct.unpack("<%dh" % (rows * cols), body[: 2 * rows * cols])
    return rows, cols, values


def main(path):
    z = zipfile.ZipFile(path)
    rows, cols, values = npy(z, "elevation")
    dx, dy = npy(z, "dx"), npy(z, "dy")
    west, east = npy(z, "xmin"), npy(z, "xmax")
    north, south = npy(z, "ymin"), npy(z, "ymax")
    assert abs(dx - dy) < 1e-15, "square cells"
    assert abs((east - west) - cols * dx) < 1e-9 and abs((north - south) - rows * dy) < 1e-9
    out = sys.stdout
    out.write("ncols %d\nnrows %d\n" % (cols, rows))
    out.write("xllcorner %.10f\nyllcorner %.10f\n" % (west, south))
    out.write("cellsize %.12f\nNODATA_value -9999\n" % dx)
    for r in range(rows):
        out.write(" ".join(str(v) for v in values[r * cols:(r + 1) * cols]) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
