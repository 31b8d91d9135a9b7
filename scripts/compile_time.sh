#!/usr/bin/env bash
# Release build time of a generated friction chain of K contacts: K masses on one belt, springs
# between neighbours, each with its own Coulomb contact against the belt.
#   scripts/compile_time.sh [K]             one mode with K switches, `- fs * sign(slipᵢ)`
#   scripts/compile_time.sh K explicit      the 2^K region modes written out (K ≤ 8)
#   scripts/compile_time.sh 0 modes         not a chain: 64 states, 64 surfaces xᵢ − 1 and 32
#                                           region modes (the sign patterns of the first five
#                                           surfaces), xᵢ' = −xᵢ + cᵢ per mode
# Prints the model's size and the time of `cargo build --release` of a crate holding only it
# (its dependencies built first, untimed).
set -euo pipefail
k=${1:-64}
form=${2:-switches}
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/src"
cat > "$dir/Cargo.toml" <<TOML
[package]
name = "chain"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
hybrid = { path = "$root" }

[workspace]
TOML
force() { # the force on mass $1 without friction
  local i=$1
  local left right
  left=$([ "$i" -gt 1 ] && echo "x$((i - 1))" || echo "0.0")
  right=$([ "$i" -lt "$k" ] && echo "x$((i + 1))" || echo "0.0")
  echo "k * ($left - 2.0 * x$i + $right)"
}
if [ "$form" = modes ]; then
  {
    echo "hybrid::model! {"
    echo "    pub model Chain {"
    printf "        state"
    for i in $(seq 1 64); do printf " x%d%s" "$i" "$([ "$i" -lt 64 ] && echo ,)"; done
    echo ";"
    for i in $(seq 1 64); do echo "        surface h$i = x$i - 1.0;"; done
    for p in $(seq 0 31); do
      printf "        mode M%d where" "$p"
      for i in $(seq 1 5); do
        bit=$(((p >> (i - 1)) & 1))
        printf " h%d %s 0%s" "$i" "$([ $bit = 1 ] && echo ">" || echo "<")" "$([ "$i" -lt 5 ] && echo ,)"
      done
      echo " {"
      for i in $(seq 1 64); do
        echo "            d(x$i) = -x$i + $(((p * 7 + i * 3) % 11)).0 * 0.25;"
      done
      echo "        }"
    done
    echo "    }"
    echo "}"
    echo "pub fn run() -> usize {"
    echo "    let m = Chain;"
    echo "    let x = hybrid::State::<64>::zeros();"
    echo "    hybrid::simulate(&m, ChainMode::M0, 0.0, x, 1.0, &hybrid::Options::default()).map_or(0, |t| t.steps.len())"
    echo "}"
  } > "$dir/src/lib.rs"
  k=64
else
{
  echo "hybrid::model! {"
  echo "    pub model Chain {"
  echo "        param k: f64 = 1.0; param fs: f64 = 0.5; param vb: f64 = 0.2;"
  printf "        state"
  for i in $(seq 1 "$k"); do printf " x%d, v%d%s" "$i" "$i" "$([ "$i" -lt "$k" ] && echo ,)"; done
  echo ";"
  for i in $(seq 1 "$k"); do echo "        surface slip$i = v$i - vb;"; done
  if [ "$form" = explicit ]; then
    for p in $(seq 0 $((2 ** k - 1))); do
      printf "        mode M%d where" "$p"
      for i in $(seq 1 "$k"); do
        bit=$(((p >> (i - 1)) & 1))
        printf " slip%d %s 0%s" "$i" "$([ $bit = 1 ] && echo ">" || echo "<")" "$([ "$i" -lt "$k" ] && echo ,)"
      done
      echo " {"
      for i in $(seq 1 "$k"); do
        bit=$(((p >> (i - 1)) & 1))
        echo "            d(x$i) = v$i; d(v$i) = $(force "$i") $([ $bit = 1 ] && echo "-" || echo "+") fs;"
      done
      echo "        }"
    done
    start="ChainMode::M0"
  else
    echo "        mode Belt {"
    for i in $(seq 1 "$k"); do
      echo "            d(x$i) = v$i; d(v$i) = $(force "$i") - fs * sign(slip$i);"
    done
    echo "        }"
    start="m.start(ChainMode::Belt, 0.0, &x)"
  fi
  echo "    }"
  echo "}"
  echo "pub fn run() -> usize {"
  echo "    let m = Chain::default();"
  echo "    let x = hybrid::State::<$((2 * k))>::zeros();"
  echo "    let o = hybrid::Options::default();"
  echo "    hybrid::simulate(&m, $start, 0.0, x, 1.0, &o).map_or(0, |t| t.steps.len())"
  echo "}"
} > "$dir/src/lib.rs"
fi
cd "$dir"
if [ "$form" = modes ]; then
  echo "model: 64 states, 64 surfaces, 32 region modes, $(wc -l < src/lib.rs) lines"
else
  echo "model: $k contacts ($form), $((2 * k)) states, $(wc -l < src/lib.rs) lines"
fi
CARGO_TARGET_DIR="$dir/target" cargo build --release -q 2>/dev/null || true
touch src/lib.rs
start=$(date +%s.%N)
CARGO_TARGET_DIR="$dir/target" cargo build --release -q
end=$(date +%s.%N)
echo "cargo build --release of the model crate: $(echo "$end - $start" | bc) s"
