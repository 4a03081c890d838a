#!/usr/bin/env bash
# compare.sh A B: compare two capture directories (capture.sh) file by file: identical
# bytes, or identical once wall-clock content is masked (timings, the output directory's
# own name, the binary's name). Recordings are compared decoded (rrd-decode.sh).
# Prints each file that is not byte-identical and how; exits 1 if any differs.
A=$(realpath "$1"); B=$(realpath "$2")
here=$(dirname "$(realpath "$0")")
mask() { # file -> masked text on stdout
  case "$1" in
    *.rrd) ;; # decoded separately
    *) sed -E \
        -e "s%$A%<OUT>%g; s%$B%<OUT>%g" -e 's/^Usage: [^ ]+ /Usage: ameoba /' \
        -e 's/(error in )[0-9.]+ s$/\1<T> s/' \
        -e 's/( expectations?, )[0-9.]+ s\)$/\1<T> s)/' -e 's/( threads, )[0-9.]+ s\)$/\1<T> s)/' \
        -e 's/, [0-9.]+ s on ([0-9]+) threads/, <T> s on \1 threads/' \
        -e 's/(substeps reference \()[0-9.]+ s\)/\1<T> s)/' \
        -e 's/^(\| [0-9.]+ \| [0-9]+ \| [0-9]+ \| [^|]+\| [^|]+\| )[0-9.]+ (\|.*)$/\1<T> \2/' \
        -e 's/(The optimiser over the 48 cells \()[0-9]+ s;/\1<T> s;/' \
        -e 's/(Whole table )[0-9.]+ s, [0-9.]+ s per cell/\1<T> s, <T> s per cell/' \
        -e 's/(candidates simulated in )[0-9.]+ s/\1<T> s/' \
        -e 's/(plans chosen by the optimiser in )[0-9.]+ s/\1<T> s/' \
        -e 's/^(planned in )[0-9.]+ s$/\1<T> s/; s/^(searched [0-9]+ headings in )[0-9.]+ s$/\1<T> s/' \
        -e 's/(REPORT.md \()[0-9.]+ s\)/\1<T> s)/' \
        -e 's/(sweeps in )[0-9.]+ s/\1<T> s/; s/(Table 2 in )[0-9.]+ s/\1<T> s/' \
        -e 's/(prototype, model A; )[0-9.]+ s\)/\1<T> s)/' \
        -e '/^## Cost/,$ s/[0-9]+\.[0-9]+ s/<T> s/g' \
        -e '/^## Cost/,$ s/^On .*, [0-9]+ threads, [0-9]{4}-[0-9]{2}-[0-9]{2}:/On <machine, date>:/' \
        -e 's/^Measured on .*\.$/Measured on <machine, date>./' \
        -e '/^## Cost/,$ s/Table 2 [0-9]+ s/Table 2 <T> s/g' \
        "$1" ;;
  esac
}
status=0; n=0
while IFS= read -r f; do
  n=$((n+1))
  a="$A/$f"; b="$B/$f"
  if [ ! -e "$b" ]; then echo "MISSING in B: $f"; status=1; continue; fi
  case "$f" in *.rrd)
    if diff -q <("$here/rrd-decode.sh" "$a") <("$here/rrd-decode.sh" "$b") >/dev/null; then echo "decoded-equal: $f"; else echo "DIFFERS (decoded): $f"; status=1; fi
    continue;; esac
  case "$f" in */table2.csv) # its last column is each cell's wall time
    if diff -q <(sed -E 's/,[0-9.]+$/,<T>/' "$a") <(sed -E 's/,[0-9.]+$/,<T>/' "$b") >/dev/null; then echo "masked-equal: $f"; else echo "DIFFERS: $f"; status=1; fi; continue;; esac
  if ! cmp -s "$a" "$b"; then
    if diff -q <(mask "$a") <(mask "$b") >/dev/null; then echo "masked-equal: $f"; else echo "DIFFERS: $f"; status=1; fi
  fi
done < <(cd "$A" && find . -type f | sort)
(cd "$B" && find . -type f | sort) | while read -r f; do [ -e "$A/$f" ] || echo "EXTRA in B: $f"; done
echo "$n files compared"
exit $status
