#!/usr/bin/env bash
# `scalestudy check-protocol` as an experimenter with their own robot uses it (their own features
# in physical units, their own clips): it runs every check `serve` runs before serving, so "ok"
# means serve starts and an error is the one serve would give; it warns (without failing) about
# texts that say left or right and about features in very different units.
# Usage: check_protocol_cli_test.sh SCALESTUDY OUT_DIR
set -euo pipefail
scalestudy=$1 out=$2
rm -rf "$out" && mkdir -p "$out/robot/videos"
fail() { echo "FAIL: $*" >&2; exit 1; }

# Speed in m/s, energy in J, duration in s, clearance in m, jerk: spreads from ~0.05 to ~30.
cat >"$out/robot/features.csv" <<'CSV'
id,speed,energy,duration,clearance,jerk
r01,0.8,120,11.0,0.31,4.0
r02,1.1,80,9.5,0.25,6.5
r03,1.4,95,8.0,0.40,5.0
r04,0.9,140,10.5,0.22,3.5
r05,1.2,60,9.0,0.35,7.0
r06,1.0,110,10.0,0.28,5.5
CSV
protocol() {  # $1: the attention check's "a", $2: the normalization, $3: the instructions
  cat <<JSON
{
  "study": {"id": "own_robot", "title": "My robot"},
  "trajectories": {"features": "robot/features.csv", "videos": "robot/videos", "normalize": "$2"},
  "consent": {"version": "1", "text": "You may stop at any time."},
  "instructions": "$3",
  "blocks": [
    {"id": "learn", "role": "learning", "feedback": {"type": "scale"}, "algorithm": "information",
     "queries": 3, "attention_checks": [{"after_query": 2, "a": "$1", "b": "$1", "expect": "equal"}]},
    {"id": "validation", "role": "validation", "feedback": {"type": "scale"}, "queries": 3}
  ],
  "completion": {"code": "DONE"}
}
JSON
}
run() {  # exit code of check-protocol and serve's refusal for the same file, outputs kept
  local name=$1; shift
  rc=0
  "$scalestudy" check-protocol "$@" >"$out/$name.out" 2>"$out/$name.err" || rc=$?
}

# The features file missing: the error names the file and the path.
protocol r01 none "Compare {A} and {B}." >"$out/p.json"
mv "$out/robot/features.csv" "$out/robot/f.csv"
run missing_set "$out/p.json"
[ $rc -eq 1 ] || fail "a missing features file: exit $rc"
grep -q "$out/p.json: trajectories.features '$out/robot/features.csv' does not exist" "$out/missing_set.err" ||
  fail "missing set: $(cat "$out/missing_set.err")"
mv "$out/robot/f.csv" "$out/robot/features.csv"

# No videos yet: an error as serve's, or counted with --allow-missing-videos.
run no_videos "$out/p.json"
[ $rc -eq 1 ] || fail "missing videos: exit $rc"
grep -q "12 videos or posters are missing" "$out/no_videos.err" || fail "videos: $(cat "$out/no_videos.err")"
run dry "$out/p.json" --allow-missing-videos
[ $rc -eq 0 ] || fail "--allow-missing-videos: exit $rc: $(cat "$out/dry.err")"
grep -q "ok: study 'own_robot'.*12 media files missing" "$out/dry.out" || fail "dry: $(cat "$out/dry.out")"
# serve refuses the same way.
serve_rc=0
"$scalestudy" serve --protocol "$out/p.json" --db "$out/s.db" --port 0 2>"$out/serve_videos.err" || serve_rc=$?
[ $serve_rc -eq 1 ] || fail "serve without videos: exit $serve_rc"
grep -q "12 videos or posters are missing" "$out/serve_videos.err" || fail "serve: $(cat "$out/serve_videos.err")"

# Web-ready clips (as media prepare makes them), one copied per trajectory.
ffmpeg -loglevel error -y -f lavfi -i testsrc=size=160x90:rate=10 -t 1 -c:v libx264 \
  -pix_fmt yuv420p -movflags +faststart "$out/clip.mp4" || fail "ffmpeg could not make a clip"
for id in r01 r02 r03 r04 r05 r06; do
  cp "$out/clip.mp4" "$out/robot/videos/$id.mp4"
  touch "$out/robot/videos/$id.jpg"
done
# Raw units: ok, with a warning that names the spreads and the fix.
run raw "$out/p.json"
[ $rc -eq 0 ] || fail "raw units: exit $rc: $(cat "$out/raw.err")"
grep -q "ok: study 'own_robot'" "$out/raw.out" || fail "raw: $(cat "$out/raw.out")"
grep -q "warning: $out/p.json: \$.trajectories: the features' spreads (standard deviations) differ by" "$out/raw.err" ||
  fail "no spread warning: $(cat "$out/raw.err")"
grep -q '"normalize": "zscore"' "$out/raw.err" || fail "no advice: $(cat "$out/raw.err")"
# z-scored: no warning, and check-protocol says so.
protocol r01 zscore "Compare {A} and {B}." >"$out/z.json"
run zscore "$out/z.json"
[ $rc -eq 0 ] || fail "zscore: exit $rc"
! grep -q "warning" "$out/zscore.err" || fail "warnings with zscore: $(cat "$out/zscore.err")"
grep -q "features normalized (zscore)" "$out/zscore.out" || fail "zscore: $(cat "$out/zscore.out")"
# A clip that is not web-ready (a phone's: another codec, the index at the end): a warning naming
# the file, the predicted wait and the fix; still ok (it is the experimenter's call).
ffmpeg -loglevel error -y -f lavfi -i testsrc=size=160x90:rate=10 -t 1 -c:v mpeg4 \
  "$out/robot/videos/r06.mp4" || fail "ffmpeg could not make the phone clip"
run phone "$out/z.json"
[ $rc -eq 0 ] || fail "phone clip: exit $rc: $(cat "$out/phone.err")"
grep -q "warning: $out/z.json: $out/robot/videos/r06.mp4: codec mpeg4: browsers play H.264" "$out/phone.err" ||
  fail "no codec warning: $(cat "$out/phone.err")"
grep -q "r06.mp4: the index (moov) is after the data" "$out/phone.err" || fail "no index warning: $(cat "$out/phone.err")"
grep -q "predicted wait before a pair plays at 1.6 Mbit/s: median" "$out/phone.err" || fail "no wait: $(cat "$out/phone.err")"
grep -q "scalestudy media prepare $out/robot/videos NEW_FOLDER" "$out/phone.err" || fail "no fix: $(cat "$out/phone.err")"
[ "$(grep -c "r0[1-5].mp4" "$out/phone.err")" -eq 0 ] || fail "good clips named: $(cat "$out/phone.err")"
cp "$out/clip.mp4" "$out/robot/videos/r06.mp4"

# An unknown normalization is an error naming the path and the choices.
protocol r01 z-score "Compare {A} and {B}." >"$out/bad_norm.json"
run bad_norm "$out/bad_norm.json"
[ $rc -eq 1 ] || fail "bad normalize: exit $rc"
grep -q "\$.trajectories.normalize: unknown feature normalization 'z-score' (expected zscore, range or none)" "$out/bad_norm.err" ||
  fail "bad normalize: $(cat "$out/bad_norm.err")"

# A text that says left or right: a warning naming the path.
protocol r01 zscore "Watch the left video, then the right one." >"$out/sides.json"
run sides "$out/sides.json"
[ $rc -eq 0 ] || fail "sides: exit $rc"
grep -q "warning: $out/sides.json: \$.instructions: says 'left'" "$out/sides.err" || fail "no side warning: $(cat "$out/sides.err")"
grep -q "{A} and {B}" "$out/sides.err" || fail "no advice: $(cat "$out/sides.err")"

# An attention check naming a trajectory the set does not have: the protocol, the JSON path and
# the set's ids, from check-protocol and from serve alike.
protocol r99 zscore "Compare {A} and {B}." >"$out/bad_id.json"
run bad_id "$out/bad_id.json"
[ $rc -eq 1 ] || fail "unknown id: exit $rc"
expected="$out/bad_id.json: \$.blocks\[0\].attention_checks\[0\].a: trajectory 'r99' is not in $out/robot/features.csv (6 trajectories: r01, r02, r03, r04, r05, r06)"
grep -q "$expected" "$out/bad_id.err" || fail "unknown id: $(cat "$out/bad_id.err")"
serve_rc=0
"$scalestudy" serve --protocol "$out/bad_id.json" --db "$out/s.db" --port 0 2>"$out/serve_id.err" || serve_rc=$?
[ $serve_rc -eq 1 ] || fail "serve with an unknown id: exit $serve_rc"
grep -q "$expected" "$out/serve_id.err" || fail "serve unknown id: $(cat "$out/serve_id.err")"
[ ! -e "$out/s.db" ] || fail "serve made a database for a protocol it refuses"

# --protocol-only: the file alone (what CI runs on the shipped protocols).
rm -r "$out/robot"
run only "$out/z.json" --protocol-only
[ $rc -eq 0 ] || fail "--protocol-only: exit $rc"
grep -q "the protocol only" "$out/only.out" || fail "only: $(cat "$out/only.out")"

# simulate's help points at the protocol mode.
"$scalestudy" simulate --help >"$out/simulate_help.out"
grep -q "scalestudy simulate --protocol FILE" "$out/simulate_help.out" || fail "simulate --help: no --protocol"
"$scalestudy" simulate --protocol --help >"$out/simulate_protocol_help.out"
grep -q -- "--true-sigma" "$out/simulate_protocol_help.out" || fail "simulate --protocol --help"
echo "check-protocol CLI test passed"
