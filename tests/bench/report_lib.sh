# Sourced by the report's test scripts: `report_setup NAME PYTHON REPO` sets py, repo, report (the script
# under test) and work (a scratch directory removed on exit), and defines fail().
report_setup() {
  test_name=$1 py=$2 repo=$3
  report="$repo/bench/report/report.py"
  work=$(mktemp -d "/tmp/povstream-$test_name.XXXXXX")
  trap 'rm -rf "$work"' EXIT
}
fail() { echo "$test_name: $*" >&2; exit 1; }
