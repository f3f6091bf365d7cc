#!/usr/bin/env bash
# Measures the studio's web build against bare eframe 0.37 hello-worlds built the same way, in
# the same run (one with eframe's default features, the baseline; one with the studio's glow
# renderer): raw and gzip sizes of each wasm module and their ratio, what each crate adds
# (scripts/wasm-crates.py on the module before wasm-opt), and the time to the first painted
# frame in headless Chromium (web/first-paint.mjs, RUNS loads each, median and range). The
# hello-world is generated in a temporary directory with the workspace's Cargo.lock, cargo
# config (the wasm32 stack size), Trunk configuration, release profile (WEB_BUILD_ENV) and
# wasm-opt setting (read from web/index.html), so the two differ only in their code. Outside CI:
# a cold run builds eframe for wasm32 three times (~30 min on 2 cores).
#
#   scripts/wasm-size.sh [RUNS]      default: 5 page loads per build
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=lib.sh
source scripts/lib.sh
runs="${1:-5}"
if [[ ! "$runs" =~ ^[1-9][0-9]*$ ]]; then
  echo "error: RUNS must be a whole number of page loads (1 or more), got '$runs'" >&2
  exit 2
fi
# shellcheck source=../web/install-tools.sh
source web/install-tools.sh
install_web_tools
unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS

work=$(mktemp -d)
servers=()
trap 'kill "${servers[@]}" 2>/dev/null || true; rm -rf "$work"' EXIT
target_dir=$(cargo_target_dir)

# The hello-worlds: one with eframe's default features (as `cargo add eframe` gives: wgpu), the
# named baseline, and one with the studio's web renderer (glow, WebGL 2); one window with a
# label, a text field, a slider and a button.
make_hello() { # DIR EFRAME_DEPENDENCY
  local dir=$1
  mkdir -p "$dir/src" "$dir/.cargo"
  cp Cargo.lock "$dir/"
  cp .cargo/config.toml "$dir/.cargo/"
  sed 's|^target = .*|target = "index.html"|' Trunk.toml >"$dir/Trunk.toml"
  cat >"$dir/Cargo.toml" <<TOML
[package]
name = "hello"
version = "0.1.0"
edition = "2024"

[dependencies]
$2
wasm-bindgen = "=0.2.130"
wasm-bindgen-futures = "0.4"
web-sys = { version = "0.3", features = ["Document", "Window", "HtmlCanvasElement"] }
TOML
  cat >"$dir/src/main.rs" <<'RUST'
#[cfg(target_arch = "wasm32")]
fn main() {
    use wasm_bindgen::JsCast as _;
    wasm_bindgen_futures::spawn_local(async {
        let document = web_sys::window().unwrap().document().unwrap();
        let canvas = document.get_element_by_id("canvas").unwrap().dyn_into::<web_sys::HtmlCanvasElement>().unwrap();
        eframe::WebRunner::new()
            .start(canvas, eframe::WebOptions::default(), Box::new(|_| Ok(Box::<Hello>::default())))
            .await
            .unwrap();
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {}

#[derive(Default)]
struct Hello {
    name: String,
    age: u32,
}

impl eframe::App for Hello {
    fn ui(&mut self, ui: &mut eframe::egui::Ui, _frame: &mut eframe::Frame) {
        eframe::egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Hello World");
            ui.text_edit_singleline(&mut self.name);
            ui.add(eframe::egui::Slider::new(&mut self.age, 0..=120).text("age"));
            if ui.button("Increment").clicked() {
                self.age += 1;
            }
            ui.label(format!("Hello '{}', age {}", self.name, self.age));
        });
    }
}
RUST
}
make_hello "$work/hello" 'eframe = "=0.37.0"'
make_hello "$work/hello_glow" 'eframe = { version = "=0.37.0", default-features = false, features = ["default_fonts", "glow"] }'
# The same Trunk attributes as the studio's page (data-wasm-opt and its parameters).
rust_link=$(python3 -c '
import re
tag = re.search(r"<link data-trunk rel=\"rust\"[^>]*>", open("web/index.html").read()).group(0)
tag = re.sub(r"href=\"[^\"]*\"", "href=\"Cargo.toml\"", tag)
print(" ".join(re.sub(r"data-bin=\"[^\"]*\"", "data-bin=\"hello\"", tag).split()))')
for dir in "$work/hello" "$work/hello_glow"; do
  cat >"$dir/index.html" <<HTML
<!DOCTYPE html>
<html><head><meta charset="utf-8">$rust_link
<style>html, body { margin: 0; width: 100%; height: 100%; overflow: hidden; } canvas { width: 100%; height: 100%; display: block; }</style>
</head><body><canvas id="canvas"></canvas></body></html>
HTML
done

build() { # NAME DIR BIN: trunk build --release of DIR into $work/NAME-dist
  local name=$1 dir=$2 bin=$3 start=$SECONDS
  (cd "$dir" && CARGO_TARGET_DIR="$target_dir" env "${WEB_BUILD_ENV[@]}" trunk build --release --offline --dist "$work/$name-dist" >"$work/$name-build.log" 2>&1) || {
    tail -30 "$work/$name-build.log" >&2
    exit 1
  }
  # The module before wasm-opt, with its name section, for the per-crate sizes.
  cp "$target_dir/wasm-bindgen/release/${bin}_bg.wasm" "$work/$name-names.wasm"
  echo "$name: built in $((SECONDS - start)) s"
}
build hello "$work/hello" hello
build hello_glow "$work/hello_glow" hello
build studio . umbra-studio

builds=(hello hello_glow studio)
declare -A raw gzip paint
for name in "${builds[@]}"; do
  wasm=$(ls "$work/$name-dist"/*.wasm)
  raw[$name]=$(stat -c %s "$wasm")
  gzip[$name]=$(gzip -9 -c "$wasm" | wc -c)
  port=$(free_port)
  python3 -m http.server "$port" --bind 127.0.0.1 --directory "$work/$name-dist" >/dev/null 2>&1 &
  servers+=($!)
  sleep 0.5
  paint[$name]=$(node web/first-paint.mjs "http://127.0.0.1:$port/" "$runs")
done

echo
for name in "${builds[@]}"; do
  python3 scripts/wasm-crates.py "$work/$name-names.wasm" 25
  echo
done
printf '%-11s %12s %12s   %s\n' build "raw bytes" "gzip bytes" "first painted frame (ms)"
for name in "${builds[@]}"; do
  printf '%-11s %12s %12s   %s\n' "$name" "${raw[$name]}" "${gzip[$name]}" "${paint[$name]}"
done
for base in hello hello_glow; do
  python3 -c "print(f'studio / $base: {${raw[studio]} / ${raw[$base]}:.2f}x raw, {${gzip[studio]} / ${gzip[$base]}:.2f}x gzip')"
done
