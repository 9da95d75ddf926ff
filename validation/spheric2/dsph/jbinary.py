#!/usr/bin/python3
"""Reads and writes DualSPHysics' JBinaryData files (the .bi4 a GenCase writes), as its format is
described in DualSPHysics 5.4's src/source/JBinaryData.h ("Structure of file JBinaryData"): a 64-byte
head, then one item: its definition (a uint size, then "\\nITEM\\n", name, hide, hide-values, two
format strings, the counts of arrays and items, the values' size), its values (kept as bytes), its
arrays (each a uint definition size, then "\\nARRAY", name, hide, type, count and data size, then the
data) and its items, recursively. Strings are a uint length and the bytes; bools are ints; all little
endian. Only what add_normals.py needs: parse, find, append an array, write back.
"""

import struct

ITEM = b"\nITEM\n"
ARRAY = b"\nARRAY"
TYPE_SIZES = {2: 4, 3: 1, 4: 1, 5: 2, 6: 2, 7: 4, 8: 4, 9: 8, 10: 8, 11: 4, 12: 8, 20: 12, 21: 12, 22: 12, 23: 24}
FLOAT3 = 22


class Reader:
    def __init__(self, data, pos, si64):
        self.d, self.p, self.si64 = data, pos, si64

    def take(self, n):
        if self.p + n > len(self.d):
            raise ValueError("JBinaryData: the file ends inside an element")
        b = self.d[self.p:self.p + n]
        self.p += n
        return b

    def uint(self):
        return struct.unpack("<I", self.take(4))[0]

    def int(self):
        return struct.unpack("<i", self.take(4))[0]

    def size(self):
        return struct.unpack("<Q", self.take(8))[0] if self.si64 else self.uint()

    def str(self):
        return self.take(self.uint())


class Array:
    def __init__(self, name, hide, type_, count, data):
        self.name, self.hide, self.type, self.count, self.data = name, hide, type_, count, data


class Item:
    def __init__(self):
        self.name, self.hide, self.hide_values = b"", 0, 0
        self.fmt_float, self.fmt_double, self.values = b"", b"", b""
        self.arrays, self.items = [], []

    def find(self, name):
        for it in self.items:
            if it.name == name:
                return it
        for it in self.items:
            r = it.find(name)
            if r is not None:
                return r
        return None

    def array(self, name):
        return next((a for a in self.arrays if a.name == name), None)


def read_item(r):
    r.uint()  # the definition's size
    if r.str() != ITEM:
        raise ValueError("JBinaryData: no ITEM code where an item begins")
    it = Item()
    it.name, it.hide, it.hide_values = r.str(), r.int(), r.int()
    it.fmt_float, it.fmt_double = r.str(), r.str()
    narrays, nitems, svalues = r.uint(), r.uint(), r.uint()
    it.values = r.take(svalues)
    for _ in range(narrays):
        r.uint()
        if r.str() != ARRAY:
            raise ValueError("JBinaryData: no ARRAY code where an array begins")
        name, hide, type_ = r.str(), r.int(), r.int()
        count, sdata = r.size(), r.size()
        it.arrays.append(Array(name, hide, type_, count, r.take(sdata)))
    for _ in range(nitems):
        it.items.append(read_item(r))
    return it


def load(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 64 or not data.startswith(b"#FileJBD "):
        raise ValueError(f"{path}: not a JBinaryData file")
    byteorder, si64 = data[60], data[61]
    if byteorder % 10 != 0:
        raise ValueError(f"{path}: big-endian JBinaryData is not supported")
    return data[:64], read_item(Reader(data, 64, bool(si64)))


def s(b):
    return struct.pack("<I", len(b)) + b


def i32(v):
    return struct.pack("<i", v)


def u32(v):
    return struct.pack("<I", v)


def item_bytes(it, si64):
    sz = (lambda v: struct.pack("<Q", v)) if si64 else u32
    base = (s(ITEM) + s(it.name) + i32(it.hide) + i32(it.hide_values) + s(it.fmt_float) + s(it.fmt_double)
            + u32(len(it.arrays)) + u32(len(it.items)) + u32(len(it.values)))
    out = [u32(len(base)), base, it.values]
    for a in it.arrays:
        abase = s(ARRAY) + s(a.name) + i32(a.hide) + i32(a.type) + sz(a.count) + sz(len(a.data))
        out += [u32(len(abase)), abase, a.data]
    for sub in it.items:
        out.append(item_bytes(sub, si64))
    return b"".join(out)


def save(path, head, root):
    si64 = bool(head[61])
    with open(path, "wb") as f:
        f.write(head + item_bytes(root, si64))


def tree(it, depth=0):
    lines = ["  " * depth + "ITEM %s (%d bytes of values)" % (it.name.decode(), len(it.values))]
    for a in it.arrays:
        lines.append("  " * depth + "  ARRAY %s type %d count %d" % (a.name.decode(), a.type, a.count))
    for sub in it.items:
        lines += tree(sub, depth + 1)
    return lines
