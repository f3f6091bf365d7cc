#!/usr/bin/env python3
"""What each crate contributes to a wasm module: the code size of its functions (from the
module's name section, so run it on the module before wasm-opt, which drops the names), like
`twiggy top` summed per crate, and the size of every section.

    scripts/wasm-crates.py MODULE.wasm [TOP]
"""
import collections
import re
import sys


def leb128(data, pos):
    value = shift = 0
    while True:
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, pos


def read_module(data):
    """Section sizes, the body size of each defined function, and the function names."""
    if data[:4] != b"\0asm":
        sys.exit("error: not a wasm module")
    sections, bodies, names, imported_functions = [], [], {}, 0
    pos = 8
    while pos < len(data):
        section_id = data[pos]
        size, pos = leb128(data, pos + 1)
        end = pos + size
        if section_id == 0:
            name_len, p = leb128(data, pos)
            name = data[p:p + name_len].decode()
            sections.append((f"custom {name}", size))
            p += name_len
            while name == "name" and p < end:
                subsection, sub_size = data[p], 0
                sub_size, p = leb128(data, p + 1)
                sub_end = p + sub_size
                if subsection == 1:  # function names
                    count, p = leb128(data, p)
                    for _ in range(count):
                        index, p = leb128(data, p)
                        length, p = leb128(data, p)
                        names[index] = data[p:p + length].decode("utf-8", "replace")
                        p += length
                p = sub_end
        else:
            sections.append((["custom", "type", "import", "function", "table", "memory", "global", "export",
                              "start", "element", "code", "data", "data count", "tag"][section_id], size))
            if section_id == 2:  # imports: count the imported functions, which come first in the index space
                count, p = leb128(data, pos)
                for _ in range(count):
                    for _ in range(2):
                        length, p = leb128(data, p)
                        p += length
                    kind = data[p]
                    p += 1
                    if kind == 0:
                        _, p = leb128(data, p)
                        imported_functions += 1
                    elif kind in (1, 2):  # table (element type first) or memory: limits
                        p += kind == 1
                        flags = data[p]
                        _, p = leb128(data, p + 1)
                        if flags & 1:
                            _, p = leb128(data, p)
                    elif kind == 3:
                        p += 2
                    elif kind == 4:
                        p += 1
                        _, p = leb128(data, p)
            if section_id == 10:
                count, p = leb128(data, pos)
                for i in range(count):
                    length, body = leb128(data, p)
                    bodies.append((imported_functions + i, length + body - p))
                    p = body + length
        pos = end
    return sections, bodies, names


def crate_of(name):
    """The crate a (demangled) function name belongs to; `<T as Trait>` impls count for T's crate."""
    name = re.sub(r"^<+(&(mut )?)?", "", name)
    name = re.sub(r"^(dyn |impl )", "", name)
    crate = re.split(r"::|\[|<| ", name, maxsplit=1)[0]
    if re.fullmatch(r"[A-Z]", crate):
        return "(blanket impls: <T as Trait>)"
    return crate or "(unnamed)"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    try:
        data = open(sys.argv[1], "rb").read()
    except OSError as error:
        sys.exit(f"error: cannot read {sys.argv[1]}: {error.strerror}")
    if len(sys.argv) > 2 and not sys.argv[2].isdigit():
        sys.exit(f"error: TOP must be a number of crates, got {sys.argv[2]!r}")
    top = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    try:
        sections, bodies, names = read_module(data)
    except (IndexError, UnicodeDecodeError) as error:
        sys.exit(f"error: {sys.argv[1]} is not a well-formed wasm module ({error})")
    print(f"{sys.argv[1]}: {len(data)} bytes")
    for name, size in sorted(sections, key=lambda s: -s[1]):
        if size >= 1000:
            print(f"  section {name:<14} {size:>10}")
    if not names:
        print("  (no name section: run it on the module before wasm-opt)")
        return
    by_crate = collections.Counter()
    for index, size in bodies:
        by_crate[crate_of(names.get(index, ""))] += size
    total = sum(by_crate.values())
    print(f"  code by crate ({len(bodies)} functions, {total} bytes):")
    for crate, size in by_crate.most_common(top):
        print(f"  {size:>10} {100 * size / total:5.1f}%  {crate}")


main()
