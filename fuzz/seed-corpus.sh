#!/bin/sh
# Seeds fuzz/corpus/<target>/ (git-ignored) from the hand-made inputs in fuzz/seeds/, the demo
# animation in assets/, and the real-world samples in ../shared/samples/ when they are there
# (for fba: the samples encoded with a built fbaview, if there is one).
# The samples are never copied into the repository itself: corpus/ is ignored.
set -eu
cd "$(dirname "$0")"
samples=../../shared/samples
for t in fap bap epf fba glb wav thrift; do
    mkdir -p "corpus/$t"
    cp seeds/"$t"/* "corpus/$t/"
    [ -f "../assets/demo.$t" ] && cp "../assets/demo.$t" "corpus/$t/"
    if [ -d "$samples" ]; then
        for f in "$samples"/*."$t"; do
            [ -f "$f" ] && cp "$f" "corpus/$t/"
        done
    fi
    echo "corpus/$t: $(ls "corpus/$t" | wc -l) files"
done
# The live take reads datagrams: the text seeds and samples, each frame's two lines joined into
# one datagram (VREng's way) and the datagrams cut apart by NUL bytes (check_live).
mkdir -p corpus/live
for f in seeds/fap/* seeds/bap/* "$samples"/*.fap "$samples"/*.bap; do
    [ -f "$f" ] || continue
    tr -d '\r' <"$f" | awk '
        /^[ \t]*$/ || /^[ \t]*#/ { next }
        { n = split($0, t, /[ \t]+/); run = 0
          for (i = 1; i <= n; i++) { if (t[i] == "0" || t[i] == "1") run++; else if (t[i] != "") break }
          if (mask != "") { printf "%s %s%c", mask, $0, 0; mask = ""; next }
          if (run >= 60) { mask = $0; next }
          printf "%s%c", $0, 0 }' >"corpus/live/$(basename "$f")"
done
echo "corpus/live: $(ls corpus/live | wc -l) files"
# The live bitstream take: each .fba seed behind a byte that picks the piece size.
mkdir -p corpus/live_fba
i=0
for f in seeds/fba/* ../assets/demo.fba; do
    [ -f "$f" ] || continue
    { printf "\\$(printf %03o $((i * 7 % 64)))"; cat "$f"; } >"corpus/live_fba/$(basename "$f")"
    i=$((i + 1))
done
echo "corpus/live_fba: $(ls corpus/live_fba | wc -l) files"
# .fba streams encoded from the samples, when a built fbaview is at hand (`cargo build`).
fbaview=""
for b in ../target/release/fbaview ../target/debug/fbaview; do
    [ -x "$b" ] && fbaview=$b && break
done
if [ -n "$fbaview" ] && [ -d "$samples" ]; then
    for f in "$samples"/*.fap "$samples"/*.bap; do
        [ -f "$f" ] || continue
        "$fbaview" convert "$f" -o "corpus/fba/$(basename "$f").fba" >/dev/null 2>&1 || true
    done
    echo "corpus/fba: $(ls corpus/fba | wc -l) files (with streams encoded from the samples)"
fi
# Inputs with lines at and beyond the reader's 1 MiB line limit, for the long fap run
# (README.md): corpus/fap-long/.
mkdir -p corpus/fap-long
awk -v L=1048576 -v dir=corpus/fap-long '
function rep(c, n,  s) { s = c; while (length(s) < n) s = s s; return substr(s, 1, n) }
BEGIN {
    for (i = 0; i < 68; i++) m = m (i ? " " : "") (i == 2 ? "1" : "0")
    printf "2.1 x 25 1\n%s\n0 5%s\n", m, rep(" ", L - 3) > (dir "/exact-limit.fap")
    printf "2.1 x 25 1\n%s\n0 5%s\n", m, rep(" ", L - 2) > (dir "/over-limit.fap")
    printf "2.1 %s 25 1\r\n%s\r\n0 5\r\n", rep("n", L - 20), m > (dir "/long-name-crlf.fap")
    printf "# %s\n2.1 x 25 3000\n", rep("c", L + 100) > (dir "/long-comment.fap")
    for (i = 0; i < 3000; i++) printf "%s\n%d %d\n", m, i, i >> (dir "/long-comment.fap")
}'
echo "corpus/fap-long: $(ls corpus/fap-long | wc -l) files"
