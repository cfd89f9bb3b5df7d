# Shared by the shell test scripts: `check` runs a command and compares its exit code, `contains`
# looks at the last command's output. Both count failures; the script sets $work first.
failures=0
check() {  # check EXPECTED_RC DESCRIPTION -- command...
  local want=$1 what=$2; shift 3
  "$@" >"$work/out.txt" 2>&1
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $what: exit $rc, expected $want"; sed 's/^/    /' "$work/out.txt" | tail -8; failures=$((failures + 1))
  else
    echo "ok:   $what"
  fi
}
contains() {  # contains TEXT DESCRIPTION: the last command's output has TEXT
  if grep -q -- "$1" "$work/out.txt"; then echo "ok:   $2"; else echo "FAIL: $2 (no '$1' in output)"; failures=$((failures + 1)); fi
}
