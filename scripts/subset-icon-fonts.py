#!/usr/bin/env python3
"""Cuts egui's two monochrome emoji fonts down to the icons Umbra's text uses.

The web build of the studio carries these subsets instead of the full fonts (743 kB of the wasm
module; see studio/src/fonts.rs). Run it after adding an icon or symbol to a UI string; the
studio's font test names any character the subsets miss.

    scripts/subset-icon-fonts.py

It reads the fonts from the `epaint_default_fonts` crate in cargo's registry (fetched by any
build of the workspace), keeps every non-ASCII character that occurs in the sources of the crates
whose text the studio shows, and writes assets/fonts/*.subset.ttf with the fonts' licences. The
glyph outlines are not changed, so the icons render exactly as with the full fonts.
"""
import glob
import os
import pathlib
import shutil
import subprocess
import sys

FONTTOOLS_VERSION = "4.69.1"
EPAINT_DEFAULT_FONTS = "epaint_default_fonts-0.37.0"
# The crates whose strings the studio displays (its own UI, diagnostics, cells, the library).
SOURCE_DIRS = ["studio/src", "engine/src", "cells/src", "node_library/src"]
# (full font, subset written to assets/fonts, licence file)
FONTS = [
    ("NotoEmoji-Regular.ttf", "NotoEmoji-Regular.subset.ttf", "OFL.txt"),
    ("emoji-icon-font.ttf", "emoji-icon-font.subset.ttf", "emoji-icon-font-mit-license.txt"),
]

root = pathlib.Path(__file__).resolve().parent.parent
try:
    import fontTools  # noqa: F401
    from fontTools import subset
    from fontTools.ttLib import TTFont
except ImportError:
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                    f"fonttools=={FONTTOOLS_VERSION}"], check=True)
    from fontTools import subset
    from fontTools.ttLib import TTFont

cargo_home = pathlib.Path(os.environ.get("CARGO_HOME", pathlib.Path.home() / ".cargo"))
found = sorted(glob.glob(str(cargo_home / "registry" / "src" / "*" / EPAINT_DEFAULT_FONTS / "fonts")))
if not found:
    sys.exit(f"error: {EPAINT_DEFAULT_FONTS} is not in {cargo_home}/registry/src (run any cargo build of the workspace first)")
fonts_dir = pathlib.Path(found[0])

used = set()
for source_dir in SOURCE_DIRS:
    for path in sorted((root / source_dir).rglob("*.rs")):
        used |= {ord(c) for c in path.read_text(encoding="utf-8") if ord(c) > 127}

out_dir = root / "assets" / "fonts"
out_dir.mkdir(parents=True, exist_ok=True)
for full_name, subset_name, licence in FONTS:
    full = TTFont(fonts_dir / full_name)
    keep = sorted(used & set(full.getBestCmap()))
    options = subset.Options()
    options.name_IDs = ["*"]
    options.notdef_outline = True
    options.drop_tables += ["FFTM"]  # FontForge's timestamps
    # The original timestamps, so the same sources give byte-identical subsets.
    font = TTFont(fonts_dir / full_name, recalcTimestamp=False)
    subsetter = subset.Subsetter(options)
    subsetter.populate(unicodes=keep)
    subsetter.subset(font)
    font.save(out_dir / subset_name)
    shutil.copyfile(fonts_dir / licence, out_dir / licence)
    size = (out_dir / subset_name).stat().st_size
    print(f"{subset_name}: {len(keep)} characters, {size} bytes (full font {(fonts_dir / full_name).stat().st_size} bytes)")
