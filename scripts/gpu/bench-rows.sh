# Sourced by device-compare.sh and verify-run.sh: `bench_rows FILE` prints
# "group: name [unit]<TAB>value" for each row of a `lfcvr bench gpu --json` file.
bench_rows() { sed -nE 's/.*"group": "([^"]*)", "name": "([^"]*)", "value": ([^,]*), "unit": "([^"]*)".*/\1: \2 [\4]\t\3/p' "$1"; }
