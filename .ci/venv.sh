# venv.sh: sourced by the scripts that test gpc's Python clients (examples/irsim/check.sh,
# python/check.sh). `make_venv DIR REQUIREMENTS` creates the virtual environment DIR afresh
# and pip-installs the requirements file into it, with one retry.
make_venv() {
  local venv=$1 requirements=$2
  echo "creating $venv (pip install -r $(basename "$requirements"))"
  if ! command -v python3 >/dev/null 2>&1; then
    apt-get update -qq && apt-get install -y -qq python3 python3-venv
  fi
  rm -rf "$venv"
  if ! python3 -m venv "$venv" 2>/dev/null; then
    # Debian's python3 keeps venv (ensurepip) in a package of its own.
    rm -rf "$venv"
    apt-get update -qq && apt-get install -y -qq python3-venv
    python3 -m venv "$venv"
  fi
  local pip=("$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$requirements")
  # One retry: a dropped connection during pip install should not fail CI.
  "${pip[@]}" || { sleep 10; "${pip[@]}"; }
}
