#!/usr/bin/env bash
# Starts `run SESSION --csv OUT.csv --progress`, waits for its first progress line (the run has
# started and Ctrl+C is handled), sends SIGINT and checks: exit code 130, the message, and a
# trace holding the steps done (a header and more than one row, fewer than the whole run).
set -u
cli=$1 session=$2 out=$3
rm -f "$out.csv" "$out.err"
"$cli" run "$session" --quiet --progress --csv "$out.csv" 2>"$out.err" &
pid=$!
for _ in $(seq 600); do  # up to 60 s for the first progress line
  grep -q "step [0-9]* of 200000" "$out.err" 2>/dev/null && break
  sleep 0.1
done
kill -INT "$pid"
wait "$pid"
rc=$?
fail() { echo "cli_interrupt: $*"; cat "$out.err"; exit 1; }
[ "$rc" = 130 ] || fail "exit code $rc, expected 130"
grep -Eq "^interrupted after [0-9]+ of 200000 steps; the outputs hold the steps done$" "$out.err" ||
  fail "no 'interrupted after ...' message"
[ -f "$out.csv" ] || fail "no trace written"
rows=$(($(wc -l <"$out.csv") - 1))
done_steps=$(sed -nE 's/^interrupted after ([0-9]+) of.*/\1/p' "$out.err")
[ "$rows" = "$done_steps" ] || fail "the trace has $rows rows, the message says $done_steps steps"
[ "$rows" -gt 1 ] && [ "$rows" -lt 200000 ] || fail "the trace has $rows rows"
echo "interrupted after $rows steps: trace and exit code as expected"
