#!/usr/bin/env bash
# Set up everything the project needs on a fresh machine, then do nothing on later runs.
# Creates .venv beside the project, installs the package with its test and dev extras, and
# re-installs only when pyproject.toml changes. Sourced by scripts/run.sh and scripts/test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
python="${PYTHON:-python3}"

# Debian packages for headless video: libosmesa6 is MuJoCo's software OpenGL (MUJOCO_GL=osmesa),
# ffmpeg the encoder mediapy calls (and ffprobe, to check videos); gcc and libc6-dev build the
# compiled actuator law (callback="compiled", bistable_robot/sim/law.c) once per machine. Checked
# with dpkg first so later runs cost no apt call. Skipped where there is no dpkg (not Debian):
# the renderer then falls back to EGL and to the imageio-ffmpeg wheel's binary, and without a
# C compiler the compiled law falls back to the Python callback with a warning.
system_packages=(libosmesa6 ffmpeg gcc libc6-dev)
if command -v dpkg > /dev/null; then
    missing=()
    for package in "${system_packages[@]}"; do
        dpkg -s "$package" > /dev/null 2>&1 || missing+=("$package")
    done
    if [ "${#missing[@]}" -gt 0 ]; then
        if [ "$(id -u)" -eq 0 ]; then
            as_root=()
        elif command -v sudo > /dev/null; then
            as_root=(sudo)
        else
            echo "bootstrap: Debian packages ${missing[*]} are missing; install them as root:" \
                "apt-get install --no-install-recommends ${missing[*]}" >&2
            exit 1
        fi
        apt_log="${TMPDIR:-/tmp}/bistable-robot-apt.log"
        echo "bootstrap: installing Debian packages ${missing[*]} (log: $apt_log)" >&2
        if ! { "${as_root[@]}" apt-get update -qq \
            && "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
                apt-get install -y -qq --no-install-recommends "${missing[@]}"; } > "$apt_log" 2>&1; then
            tail -n 20 "$apt_log" >&2
            echo "bootstrap: installing Debian packages ${missing[*]} failed (log above, also in $apt_log)" >&2
            exit 1
        fi
    fi
fi

if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
stamp="$venv/.bistable-robot-installed"
want="$(sha256sum "$root/pyproject.toml" | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    # pip's and setuptools' chatter goes to a log, shown only if the install fails.
    log="$venv/install.log"
    if ! { "$venv/bin/python" -m pip install --upgrade pip && "$venv/bin/python" -m pip install -e "$root[dev]"; } > "$log" 2>&1; then
        cat "$log" >&2
        echo "bootstrap: installing the project failed (log above, also in $log)" >&2
        exit 1
    fi
    echo "$want" > "$stamp"
fi
