#!/usr/bin/env bash
# `scalestudy serve` as an experimenter runs it: refuses a study whose videos are missing, makes a
# missing database folder and keeps the database its owner's only (0600), serves the demo
# protocol, plays bots against it with `scalestudy bot`, logs one line per request with tokens
# masked, and stops cleanly on SIGTERM; `serve --studies DIR` serves a folder and SIGHUP adds a
# new file's study. Usage: serve_cli_test.sh SCALESTUDY SOURCE_DIR OUT_DIR
set -euo pipefail
scalestudy=$1 source_dir=$2 out=$3
rm -rf "$out" && mkdir -p "$out/study_protocols"
cp "$source_dir/study_protocols/demo_driver.json" "$out/study_protocols/"
protocol="$out/study_protocols/demo_driver.json"
fail() { echo "FAIL: $*" >&2; [ -f "$out/serve.err" ] && tail -20 "$out/serve.err" >&2; exit 1; }
# wait_for FILE PATTERN MESSAGE [SHOW]: waits until FILE has a line matching PATTERN (however
# long a busy machine takes); the server $server exiting meanwhile fails with MESSAGE and SHOW's
# text.
wait_for() {
  until grep -q "$2" "$1" 2>/dev/null; do
    kill -0 "$server" 2>/dev/null || fail "$3${4:+: $(cat "$4")}"
    sleep 0.1
  done
}

# No trajectory set yet: the error says how to make it.
if "$scalestudy" serve --protocol "$protocol" --db "$out/s.db" --port 0 2>"$out/err1"; then fail "served without a set"; fi
grep -q "envs generate driver --n 200 --seed 2021" "$out/err1" || fail "no hint: $(cat "$out/err1")"

"$scalestudy" envs generate driver --n 200 --seed 2021 --out "$out/data/demo_driver" >/dev/null
# Videos missing: refused unless asked for a dry run.
if "$scalestudy" serve --protocol "$protocol" --db "$out/s.db" --port 0 2>"$out/err2"; then fail "served without videos"; fi
grep -q "400 videos or posters are missing" "$out/err2" || fail "no missing-video message: $(cat "$out/err2")"

# A bad --seed or --registrations-per-minute is a usage error that names the option.
for bad in "--seed -1" "--seed 9007199254740992" "--seed 12x" "--registrations-per-minute -1"; do
  rc=0
  # shellcheck disable=SC2086  # the option and its value are two words
  "$scalestudy" serve --protocol "$protocol" --db "$out/s.db" --port 0 $bad 2>"$out/err_usage" || rc=$?
  [ $rc -eq 2 ] || fail "serve $bad: exit $rc, expected 2"
  grep -q -- "${bad%% *}" "$out/err_usage" || fail "serve $bad: message does not name the option: $(cat "$out/err_usage")"
done

# A database this user cannot write is refused at start, saying what to do (today's alternative
# would be a server whose every write gets 503). The superuser may write anything, so as root
# the server runs as nobody.
as_other=()
[ "$(id -u)" -eq 0 ] && as_other=(runuser -u nobody --)
mkdir -p "$out/locked" "$out/shared"
chmod 755 "$out" "$out/locked"
[ ${#as_other[@]} -eq 0 ] && chmod 555 "$out/locked"
if "${as_other[@]}" "$scalestudy" serve --protocol "$protocol" --db "$out/locked/s.db" --port 0 \
    --allow-missing-videos 2>"$out/err3"; then fail "served on an unwritable folder"; fi
grep -q "the folder $out/locked is not writable by this user" "$out/err3" || fail "no folder message: $(cat "$out/err3")"
grep -q "give this user write access to the folder" "$out/err3" || fail "no advice: $(cat "$out/err3")"
touch "$out/shared/s.db"
chmod 777 "$out/shared"
if [ ${#as_other[@]} -eq 0 ]; then chmod 444 "$out/shared/s.db"; else chmod 644 "$out/shared/s.db"; fi
if "${as_other[@]}" "$scalestudy" serve --protocol "$protocol" --db "$out/shared/s.db" --port 0 \
    --allow-missing-videos 2>"$out/err4"; then fail "served on an unwritable database file"; fi
grep -q "$out/shared/s.db is not writable by this user" "$out/err4" || fail "no file message: $(cat "$out/err4")"
chmod 755 "$out/locked"

# A database in a folder that does not exist yet: the folder is made. An existing database that
# other users may read gets a warning naming the fix.
mkdir -p "$out/old"
touch "$out/old/s.db" && chmod 644 "$out/old/s.db"
"$scalestudy" serve --protocol "$protocol" --db "$out/old/s.db" --web "$out/no-pages" --allow-missing-videos \
  >/dev/null 2>"$out/err5" || true
grep -q "can be read by other users of this machine.*chmod 600 $out/old/s.db" "$out/err5" ||
  fail "no warning about a readable database: $(cat "$out/err5")"

"$scalestudy" serve --protocol "$protocol" --db "$out/new/folder/s.db" --port 0 --allow-missing-videos \
  >"$out/serve.out" 2>"$out/serve.err" &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
# Ready when it prints the link (however long a busy machine takes); an exit is a failure.
wait_for "$out/serve.out" "participant link" "serve exited before printing the link" "$out/serve.out"
port=$(sed -n 's/.* on 127\.0\.0\.1:\([0-9]*\) .*/\1/p' "$out/serve.out")
[ -n "$port" ] || fail "no port printed: $(cat "$out/serve.out")"
grep -q "participant link:  http://127.0.0.1:$port/s/demo_driver" "$out/serve.out" || fail "no participant link"
[ -f "$out/new/folder/s.db.secret" ] || fail "no secret file"
grep -q "experimenter link: http://127.0.0.1:$port/admin" "$out/serve.out" || fail "no experimenter link"
admin_token=$(sed -n 's/.*admin token (shown this once, only its hash is kept): \([A-Za-z0-9_-]*\)$/\1/p' "$out/serve.out")
[ ${#admin_token} -eq 32 ] || fail "no admin token printed: $(cat "$out/serve.out")"
[ "$(stat -c %a "$out/new/folder/s.db.secret")" = 600 ] || fail "secret file readable by others"
grep -q "created the folder $out/new/folder" "$out/serve.err" || fail "no message about the new folder"
# What the study stores is its owner's only: the database, its WAL and shared-memory files.
for file in s.db s.db-wal s.db-shm; do
  [ -f "$out/new/folder/$file" ] || fail "no $file"
  [ "$(stat -c %a "$out/new/folder/$file")" = 600 ] || fail "$file has mode $(stat -c %a "$out/new/folder/$file")"
done

"$scalestudy" bot --url "http://127.0.0.1:$port" --protocol "$protocol" --participants 3 \
  --concurrency 3 --seed 5 >"$out/bot.out" || fail "bot run: $(cat "$out/bot.out")"
grep -q "completed 3 of 3 participants" "$out/bot.out" || fail "bot summary: $(cat "$out/bot.out")"
grep -q "errors: none" "$out/bot.out" || fail "bot errors: $(cat "$out/bot.out")"
grep -Eq "^answer/query/learning +[0-9]+ " "$out/bot.out" || fail "no latency line: $(cat "$out/bot.out")"

# The printed admin token opens the admin API (and only it).
code=$(curl -s -o /dev/null -w '%{http_code}' -H "Authorization: Bearer $admin_token" "http://127.0.0.1:$port/api/admin/studies/demo_driver" 2>/dev/null || echo skip)
[ "$code" = skip ] || [ "$code" = 200 ] || fail "admin API with the printed token: $code"
code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/admin/studies/demo_driver" 2>/dev/null || echo skip)
[ "$code" = skip ] || [ "$code" = 401 ] || fail "admin API without a token: $code"
# SIGHUP rereads a studies folder; with one protocol file there is nothing to reread, and the
# server goes on.
kill -HUP $server
wait_for "$out/serve.err" "SIGHUP: nothing to reread" "SIGHUP stopped serve"
kill -TERM $server
rc=0; wait $server || rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "exit code $rc after SIGTERM"
grep -q "SIGTERM, stopping" "$out/serve.err" || fail "no shutdown message"
grep -q "stopped" "$out/serve.err" || fail "did not finish shutting down"
# One log line per request: method, masked path, status, duration; never a token.
grep -Eq 'POST /api/participants/\{token\}/steps/[0-9a-f]+ 200 [0-9.]+ ms$' "$out/serve.err" || fail "no answer log line"
grep -Eq 'GET /api/participants/\{token\}/step 200' "$out/serve.err" || fail "no step log line"
if grep -Eq '/participants/[A-Za-z0-9_-]{32}' "$out/serve.err"; then fail "a token in the log"; fi
if grep -qF -- "$admin_token" "$out/serve.err"; then fail "the admin token in the log"; fi
# The study kept its data: 3 participants completed.
completed=$(sqlite3 "$out/new/folder/s.db" "SELECT COUNT(*) FROM participants WHERE status = 'completed'" 2>/dev/null || echo skip)
[ "$completed" = skip ] || [ "$completed" = 3 ] || fail "completed participants: $completed"

# A lab's server: every protocol of a folder on one database; SIGHUP adds a new file's study.
mkdir -p "$out/studies"
cp "$protocol" "$out/studies/demo_driver.json"
"$scalestudy" serve --studies "$out/studies" --protocol "$protocol" --port 0 2>"$out/err6" &&
  fail "served --studies with --protocol"
grep -q "either --protocol FILE or --studies DIR" "$out/err6" || fail "no usage message: $(cat "$out/err6")"
"$scalestudy" serve --studies "$out/studies" --db "$out/lab/lab.db" --port 0 --allow-missing-videos \
  --quiet >"$out/lab.out" 2>"$out/lab.err" &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
wait_for "$out/lab.out" "experimenter link" "serve --studies exited" "$out/lab.err"
port=$(sed -n 's/.* on 127\.0\.0\.1:\([0-9]*\) .*/\1/p' "$out/lab.out" | head -1)
sed 's/"id": "demo_driver"/"id": "lab_second"/' "$protocol" >"$out/studies/lab_second.json"
kill -HUP $server
wait_for "$out/lab.err" "studies reread: added \[lab_second\] reloaded \[\] closed \[\] unchanged \[demo_driver\]" \
  "SIGHUP stopped serve --studies"
"$scalestudy" bot --url "http://127.0.0.1:$port" --protocol "$out/studies/lab_second.json" \
  --participants 1 >"$out/bot2.out" || fail "bot run on the added study: $(cat "$out/bot2.out")"
grep -q "completed 1 of 1 participants" "$out/bot2.out" || fail "bot summary: $(cat "$out/bot2.out")"
kill -TERM $server
rc=0; wait $server || rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "serve --studies: exit code $rc after SIGTERM"
echo "serve CLI test passed (port $port)"
