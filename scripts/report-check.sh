#!/usr/bin/env bash
# The campaign report in a real headless browser (Debian's chromium): a 300-run default
# campaign, `airdrop report`, then chromium renders it offline; the check fails unless every
# chart image decoded and the screenshot is not blank. With an argument, the screenshot is
# copied there (scripts/gallery.sh uses it for the README's image).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"
if ! command -v chromium > /dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_="sudo"
    $sudo_ apt-get update -q > /dev/null
    $sudo_ apt-get install -y -q chromium > /dev/null
fi
cargo build --release --quiet --bin airdrop
bin="$repo/target/release/airdrop"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp campaigns/*.toml "$work/"
sed -i 's/^runs = 3700$/runs = 300/' "$work/heavy-cargo-dispersion.toml"
"$bin" run "$work/heavy-cargo-dispersion.toml" --out "$work/hc300" --quiet
"$bin" report "$work/hc300" --out "$work/report.html" 2> /dev/null
charts=$(grep -o 'class="chart"' "$work/report.html" | wc -l)
[ "$charts" -gt 0 ] || { echo "report-check: no chart in the report" >&2; exit 1; }
# Nothing is fetched from the network: no http(s) source or link in the page.
if grep -Eq '(src|href)="https?:' "$work/report.html"; then
    echo "report-check: the report refers to the network" >&2; exit 1
fi
chrome() {
    chromium --headless --no-sandbox --disable-gpu --no-first-run \
        --disable-background-networking --disable-component-update --disable-sync \
        --user-data-dir="$work/profile-$1" "${@:2}" 2> "$work/chromium-$1.log"
}
# The page marks on its body how many chart images decoded once loaded.
chrome dom --virtual-time-budget=15000 --dump-dom "file://$work/report.html" > "$work/dom.html"
loaded=$(grep -o 'data-charts-loaded="[0-9]*/[0-9]*"' "$work/dom.html" | head -1)
if [ "$loaded" != "data-charts-loaded=\"$charts/$charts\"" ]; then
    echo "report-check: chart images decoded: ${loaded:-none} (want $charts/$charts)" >&2; exit 1
fi
chrome shot --window-size=1280,2000 --hide-scrollbars --screenshot="$work/report.png" "file://$work/report.html"
# Not blank: decode the PNG (zlib and the five PNG filters, stdlib only) and count the
# pixels that are not the white background.
python3 - "$work/report.png" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, w = 8, b"", 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        assert depth == 8 and colour in (2, 6), (depth, colour)
        bpp = 3 if colour == 2 else 4
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw, stride = zlib.decompress(idat), w * bpp
prev, dark = bytearray(stride), 0
for y in range(h):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    dark += sum(1 for i in range(0, stride, bpp) if min(line[i:i + 3]) < 200)
    prev = line
share = dark / (w * h)
print(f"report-check: {w}x{h} screenshot, {100 * share:.1f} % non-white pixels")
assert share > 0.02, "the screenshot is blank"
PY
echo "report-check: $charts of $charts chart images decoded in chromium"
if [ $# -ge 1 ]; then cp "$work/report.png" "$1"; fi
