//! The studio's fonts: egui's defaults (Ubuntu Light, Hack, egui's icons) and, for the icons of
//! the UI (📂 ▶ ⚠ 🔁 …), the two monochrome emoji fonts egui ships — Noto Emoji, then
//! emoji-icon-font, with egui's scales.
//!
//! Natively these are egui's full emoji fonts, so emoji typed into names render too. The web
//! build carries subsets with only the characters Umbra's own text uses (`assets/fonts/`, made by
//! `scripts/subset-icon-fonts.py`, 19 kB instead of 743 kB of the wasm module); any other
//! character is drawn by the browser, which eframe asks for glyphs its fonts lack. The subsets
//! keep the original outlines and take the same place in the fallback order, so the UI looks the
//! same in both (the test below checks every character of the UI's strings).

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};

/// Noto Emoji (SIL Open Font License 1.1, `assets/fonts/OFL.txt`) cut to the UI's characters.
pub const NOTO_EMOJI_SUBSET: &[u8] = include_bytes!("../../assets/fonts/NotoEmoji-Regular.subset.ttf");

/// emoji-icon-font by John Slegers (MIT, `assets/fonts/emoji-icon-font-mit-license.txt`) cut to
/// the UI's characters.
pub const EMOJI_ICON_SUBSET: &[u8] = include_bytes!("../../assets/fonts/emoji-icon-font.subset.ttf");

/// egui's names and scales of its emoji fonts, in fallback order (`epaint::FontDefinitions`).
const EMOJI_FONTS: [(&str, f32); 2] = [("NotoEmoji-Regular", 0.81), ("emoji-icon-font", 0.90)];

/// Installs the studio's fonts. Takes effect at once when called before any text is laid out in
/// the pass.
pub fn install(ctx: &egui::Context) {
    ctx.set_fonts(definitions());
}

/// The studio's fonts on this target: on the web, egui's defaults (built without emoji fonts)
/// with the icon subsets; natively, egui's defaults with its full emoji fonts. Either way the
/// monospace font (Hack) is the last fallback of the proportional family, so arrows and logic
/// symbols (→ ⇉ ∃ ●) render in labels too.
pub fn definitions() -> FontDefinitions {
    let mut fonts = FontDefinitions::default();
    if cfg!(target_arch = "wasm32") {
        use_icon_subsets(&mut fonts);
    }
    if let Some(family) = fonts.families.get_mut(&FontFamily::Proportional)
        && !family.iter().any(|name| name == "Hack")
    {
        family.push("Hack".to_owned());
    }
    fonts
}

/// Makes egui's two emoji fonts the icon subsets: replaces their data where egui has them and
/// otherwise adds them after the fonts already in each family, where egui would put them.
pub fn use_icon_subsets(fonts: &mut FontDefinitions) {
    for ((name, scale), data) in EMOJI_FONTS.into_iter().zip([NOTO_EMOJI_SUBSET, EMOJI_ICON_SUBSET]) {
        let font = FontData::from_static(data).tweak(FontTweak { scale, ..FontTweak::default() });
        fonts.font_data.insert(name.to_owned(), Arc::new(font));
        for family in [FontFamily::Proportional, FontFamily::Monospace] {
            let names = fonts.families.entry(family).or_default();
            if !names.iter().any(|existing| existing == name) {
                names.push(name.to_owned());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::{BTreeMap, BTreeSet};
    use std::path::Path;

    use super::*;

    /// The crates whose strings the studio shows (the same list as `scripts/subset-icon-fonts.py`).
    const SOURCE_DIRS: [&str; 4] = ["studio/src", "engine/src", "cells/src", "node_library/src"];

    /// The non-ASCII characters in string and character literals of a Rust source (comments
    /// skipped; raw strings and escapes handled well enough for this purpose).
    fn literal_characters(source: &str, out: &mut BTreeSet<char>) {
        let chars: Vec<char> = source.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            match chars[i] {
                '/' if chars.get(i + 1) == Some(&'/') => {
                    while i < chars.len() && chars[i] != '\n' {
                        i += 1;
                    }
                }
                '/' if chars.get(i + 1) == Some(&'*') => {
                    i += 2;
                    while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                        i += 1;
                    }
                    i += 2;
                }
                'r' if matches!(chars.get(i + 1), Some('"' | '#')) && (i == 0 || !chars[i - 1].is_alphanumeric()) => {
                    let hashes = chars[i + 1..].iter().take_while(|c| **c == '#').count();
                    i += 1 + hashes;
                    if chars.get(i) != Some(&'"') {
                        continue;
                    }
                    i += 1;
                    let closing: Vec<char> = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
                    while i < chars.len() && !chars[i..].starts_with(&closing) {
                        if !chars[i].is_ascii() {
                            out.insert(chars[i]);
                        }
                        i += 1;
                    }
                    i += closing.len();
                }
                '"' => {
                    i += 1;
                    while i < chars.len() && chars[i] != '"' {
                        if chars[i] == '\\' {
                            i += 1;
                        } else if !chars[i].is_ascii() {
                            out.insert(chars[i]);
                        }
                        i += 1;
                    }
                    i += 1;
                }
                '\'' if chars.get(i + 2) == Some(&'\'') => {
                    if !chars[i + 1].is_ascii() {
                        out.insert(chars[i + 1]);
                    }
                    i += 3;
                }
                _ => i += 1,
            }
        }
    }

    fn ui_characters() -> BTreeSet<char> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut characters = BTreeSet::new();
        let mut pending: Vec<_> = SOURCE_DIRS.iter().map(|dir| root.join(dir)).collect();
        while let Some(dir) = pending.pop() {
            for entry in std::fs::read_dir(&dir).expect("the crate sources are readable") {
                let path = entry.expect("a directory entry").path();
                if path.is_dir() {
                    pending.push(path);
                } else if path.extension().is_some_and(|ext| ext == "rs") {
                    let source = std::fs::read_to_string(&path).expect("a Rust source is UTF-8");
                    literal_characters(&source, &mut characters);
                }
            }
        }
        characters
    }

    /// For each character, the fonts of `family` that have it, in fallback order.
    fn coverage(fonts: FontDefinitions, family: &FontFamily) -> BTreeMap<char, Vec<String>> {
        let ctx = egui::Context::default();
        ctx.set_fonts(fonts);
        // The pass applies the fonts; its font-atlas upload is not needed here.
        ctx.run_ui(egui::RawInput::default(), |_| {}).textures_delta.clear();
        ctx.fonts_mut(|fonts| fonts.characters(family).clone())
    }

    #[test]
    fn the_lexer_finds_literals_and_skips_comments() {
        let mut found = BTreeSet::new();
        literal_characters("// ✗ comment\nlet a = \"▶ \\\" ⚠\"; /* ✓ */ let b = '●'; let c = r#\"📂 \"# ; 'x: loop {}", &mut found);
        assert_eq!(found, BTreeSet::from(['▶', '⚠', '●', '📂']));
    }

    #[test]
    fn the_icon_subsets_render_every_character_of_the_ui_as_the_full_fonts_do() {
        let characters = ui_characters();
        assert!(characters.contains(&'📂') && characters.contains(&'⚠'), "the scan found the UI's icons: {characters:?}");
        let mut subset = definitions();
        use_icon_subsets(&mut subset);
        for family in [FontFamily::Proportional, FontFamily::Monospace] {
            let full = coverage(definitions(), &family);
            let cut = coverage(subset.clone(), &family);
            for c in &characters {
                let Some(fonts) = full.get(c) else { continue };
                assert_eq!(
                    cut.get(c),
                    Some(fonts),
                    "{c:?} (U+{:04X}) in {family:?}: the full fonts draw it from {fonts:?}; run scripts/subset-icon-fonts.py",
                    u32::from(*c)
                );
            }
        }
    }
}
