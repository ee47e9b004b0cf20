#!/usr/bin/env bash
# Checks a built bsolid wheel the way a user without Rust would meet it (run by
# `make wheel`):
#
#   scripts/wheel_check.sh dist/bsolid-*.whl
#
# 1. The extension inside it: x86-64 code outside the kernels' AVX2+FMA and
#    AVX-512 copies (bsolid_core::simd::run_*) is baseline (no VEX-encoded
#    instruction, so no SIGILL on a CPU without AVX), those copies exist, and
#    no fused multiply-add is left to a library call. Read with objdump, when
#    it is there.
# 2. A fresh virtual environment in a temporary folder, with a PATH that has no
#    cargo or rustc: pip installs the wheel (numpy and matplotlib from the
#    package index), and scripts/wheel_smoke.py runs there.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 1 ] && [ -f "$1" ] || { echo "usage: $0 WHEEL (one .whl file)" >&2; exit 2; }
wheel=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "== $(basename "$wheel") ($(du -k "$wheel" | cut -f1) KiB)"
case $(basename "$wheel") in
  *-abi3-*) ;;
  *) echo "not an abi3 wheel" >&2; exit 1 ;;
esac

# ---- 1. the machine code -------------------------------------------------------
if [ "$(uname -m)" = x86_64 ] && command -v objdump >/dev/null; then
  (cd "$tmp" && unzip -q "$wheel" 'bsolid/_core*.so')
  so=$(ls "$tmp"/bsolid/_core*.so)
  objdump -d -C --no-show-raw-insn "$so" > "$tmp/dis.txt"
  # per function: how many instructions use a ymm register or are VEX-encoded
  # (AVX mnemonics start with v: vmovupd, vfmadd231pd, vbroadcastsd, vzeroupper ...)
  awk '
    # one function per address (demangled names drop the generic arguments)
    /^[0-9a-f]+ <.*>:$/ { fn = $1 " " substr($0, index($0, "<") + 1); sub(/>:$/, "", fn); next }
    /^ *[0-9a-f]+:\t/ {
      n[fn]++
      split($0, part, "\t"); ins = part[2]
      if (ins ~ /^v[a-z0-9]+ / || ins ~ /%ymm/ || ins ~ /^vzeroupper/) avx[fn]++
      if (ins ~ /^(call|jmp) .*<fma(@plt)?>$/) libfma++
    }
    END {
      for (f in n) {
        if (f ~ /bsolid_core::simd::run_(avx2_fma|avx512)/) { kern++; kavx += avx[f] + 0; continue }
        # the fma of compiler_builtins, behind its own CPU check (and never called: libfma)
        if (f ~ / compiler_builtins::.*::fma_with_fma4?$/) continue
        base++
        if (avx[f] > 0) { bad++; print "  AVX outside the dispatched copies: " f " (" avx[f] " instructions)" }
      }
      printf "  %d functions of baseline code without AVX instructions; %d kernel copies for AVX2+FMA or AVX-512 (%d AVX instructions)\n", base - bad, kern, kavx
      if (libfma > 0) { print "  fused multiply-adds left to a library call: " libfma; exit 1 }
      if (bad > 0 || kern == 0) exit 1
    }' "$tmp/dis.txt"
  grep -q 'vfmadd' "$tmp/dis.txt" || { echo "  no vfmadd instruction in the kernels" >&2; exit 1; }
else
  echo "  (no x86-64 objdump here: the machine code is not checked)"
fi

# ---- 2. a fresh environment without Rust ----------------------------------------
# PATH without the toolchain (and without the project's own venv)
clean=
IFS=: read -ra dirs <<< "$PATH"
for d in "${dirs[@]}"; do
  [ -n "$d" ] || continue
  [ -x "$d/cargo" ] || [ -x "$d/rustc" ] || [ -x "$d/maturin" ] && continue
  clean=${clean:+$clean:}$d
done
python=$(PATH=$clean command -v "${PYTHON:-python3}")
env -u VIRTUAL_ENV -u CARGO_HOME -u RUSTUP_HOME -u BSOLID_SIMD PATH="$clean" bash -euo pipefail -c '
  if command -v cargo || command -v rustc; then echo "a Rust toolchain is still on PATH" >&2; exit 1; fi
  "$1" -m venv "$2/venv"
  "$2/venv/bin/python" -m pip install -q "$3"
  cd "$2"
  "$2/venv/bin/python" -c "import sys; print(\"python\", sys.version.split()[0], \"in\", sys.prefix)"
  "$2/venv/bin/python" "$4"
' _ "$python" "$tmp" "$wheel" "$here/wheel_smoke.py"
