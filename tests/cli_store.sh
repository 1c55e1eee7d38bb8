#!/bin/sh
# The session store from the command line under contention (the CLI tests cli.store_*):
#   cli_store.sh busy CLI HOLD_LOCK OUT   a run while another process holds the store's lock
#   cli_store.sh concurrent CLI OUT       four runs writing one new store at once
# Prints what the commands print (and their exit codes) for cli_check.cmake to match.
set -u
mode=$1
cli=$2
session=tests/data/linear_double_integrator.yaml

if [ "$mode" = busy ]; then
  hold=$3
  store=$4/cli_store_busy.db
  rm -f "$store" "$store".*
  "$cli" run "$session" --quiet --store "$store" || exit 1
  "$hold" "$store" "$store.locked" 30 &
  holder=$!
  while [ ! -e "$store.locked" ]; do sleep 0.05; done
  "$cli" run "$session" --quiet --store "$store" --store-wait 0.5 --csv "$4/cli_store_busy_trace.csv"
  echo "exit code $?"
  kill "$holder"
  wait "$holder"
  ls "$store".unsaved-*
  "$cli" sessions show --store "$store" --name "Double integrator step"
elif [ "$mode" = concurrent ]; then
  store=$3/cli_store_concurrent.db
  rm -f "$store" "$store".*
  for i in 1 2 3 4; do
    ("$cli" run "$session" --quiet --store "$store"; echo "exit code $?") > "$store.out$i" 2>&1 &
  done
  wait
  cat "$store".out*
  "$cli" sessions show --store "$store" --name "Double integrator step"
else
  echo "cli_store.sh: unknown mode '$mode'" >&2
  exit 2
fi
