#!/usr/bin/env bash
# `scalestudy simulate --protocol` as an experimenter runs it: a finished run writes its files and
# leaves no temporary database behind; Ctrl-C (SIGINT) or SIGTERM in the middle of a run removes
# the databases of the replications under way; a scratch folder it cannot write is an error that
# says what to do. TMPDIR points at a folder of the test's own, so /dev/shm is not touched.
# Usage: simulate_protocol_cli_test.sh SCALESTUDY SOURCE_DIR OUT_DIR
set -euo pipefail
scalestudy=$1 source_dir=$2 out=$3
rm -rf "$out" && mkdir -p "$out/study_protocols" "$out/scratch"
cp "$source_dir/study_protocols/fetch_experiment2.json" "$out/study_protocols/"
protocol="$out/study_protocols/fetch_experiment2.json"
"$scalestudy" envs generate fetch --out "$out/data/fetch" >/dev/null 2>&1
fail() { echo "FAIL: $*" >&2; exit 1; }
export TMPDIR="$out/scratch"

# A finished run: its summary, its two files, and an empty scratch folder.
"$scalestudy" simulate --protocol "$protocol" --participants 3 --replications 2 --search-n 4 -q \
  --out "$out/design" >"$out/stdout" 2>"$out/stderr" || fail "simulate failed: $(cat "$out/stderr")"
grep -q "smallest N with 80 % power:" "$out/stdout" || fail "no smallest N: $(cat "$out/stdout")"
[ -s "$out/design/simulation.json" ] && [ -s "$out/design/report.html" ] || fail "files missing"
[ -z "$(ls -A "$out/scratch")" ] || fail "a finished run left $(ls -A "$out/scratch")"

# Stopped in the middle: once a replication's database exists, a signal ends the run with
# 128 + the signal and nothing stays in the scratch folder.
for signal in INT TERM; do
  "$scalestudy" simulate --protocol "$protocol" --participants 14 --replications 200 -q \
    >/dev/null 2>"$out/stopped.err" &
  pid=$!
  for _ in $(seq 1 600); do
    [ -n "$(find "$out/scratch" -name study.sqlite3 2>/dev/null)" ] && break
    sleep 0.05
  done
  [ -n "$(find "$out/scratch" -name study.sqlite3)" ] || fail "no replication database appeared"
  kill -s "$signal" "$pid"
  rc=0
  wait "$pid" || rc=$?
  expected=$((128 + $(kill -l "$signal")))
  [ $rc -eq $expected ] || fail "SIG$signal: exit $rc, expected $expected"
  grep -q "temporary databases are removed" "$out/stopped.err" || fail "SIG$signal: $(cat "$out/stopped.err")"
  [ -z "$(ls -A "$out/scratch")" ] || fail "SIG$signal left $(find "$out/scratch")"
done

# A scratch folder that cannot be written: exit 1, the folder named, TMPDIR suggested. The
# superuser may write anything, so as root the command runs as nobody.
as_other=()
[ "$(id -u)" -eq 0 ] && as_other=(runuser -u nobody --)
mkdir -p "$out/readonly"
chmod 755 "$out" "$out/study_protocols" "$out/data" "$out/data/fetch"
chmod 644 "$out/study_protocols/fetch_experiment2.json" "$out/data/fetch/"*
chmod 555 "$out/readonly"
rc=0
"${as_other[@]}" env TMPDIR="$out/readonly" "$scalestudy" simulate --protocol "$protocol" \
  --participants 3 --replications 1 -q 2>"$out/readonly.err" >/dev/null || rc=$?
[ $rc -eq 1 ] || fail "read-only scratch: exit $rc, expected 1: $(cat "$out/readonly.err")"
grep -q "cannot make a scratch folder $out/readonly/" "$out/readonly.err" || fail "no folder named: $(cat "$out/readonly.err")"
grep -q "TMPDIR" "$out/readonly.err" || fail "no hint: $(cat "$out/readonly.err")"
echo "simulate --protocol CLI: ok"
