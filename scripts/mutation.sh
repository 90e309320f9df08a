#!/bin/sh
# Mutation testing (mutmut, configured in pyproject.toml [tool.mutmut]) of the mutated modules
# (kinematics, the angle indicator, the body clearance, the reports, the HTTP API) a change
# touched, then the table docs/TESTING.md keeps. Not part of CI: slow.
#
#   scripts/mutation.sh            those modules changed against main (committed and not)
#   scripts/mutation.sh BASE       those modules changed against another branch or commit
#   scripts/mutation.sh --all      every module of the table in docs/TESTING.md (hours)
#
# Runs at the lowest priority with MUTMUT_CHILDREN (default 1) parallel tests, from the
# repository root; mutmut keeps its copies and results in ./mutants (git-ignored), so a
# second run only retries what changed. `mutmut results` and `mutmut show NAME` read them.
set -eu
cd "$(git rev-parse --show-toplevel)"
PY=${PYTHON:-python}
MUTMUT=${MUTMUT:-mutmut}  # the command, not `python -m mutmut` (mutmut advises against it)
CHILDREN=${MUTMUT_CHILDREN:-1}

# The files pyproject.toml's only_mutate names (mutmut mutates no other).
MUTATED='^(yanarm_core/(kinematics/[^/]*|design/indicator|body/clearance|report/[^/]*)|app/api/[^/]*)\.py$'
if [ "${1:-}" = "--all" ]; then
    modules=$(git ls-files 'yanarm_core/*.py' | grep -E "$MUTATED" | grep -v '__init__\.py$')
else
    base=${1:-main}
    modules=$( { git diff --name-only "$base"...HEAD; git diff --name-only HEAD; } \
        | grep -E "$MUTATED" | grep -v '__init__\.py$' | sort -u || true)
fi
if [ -z "$modules" ]; then
    echo "mutation: no mutated module (pyproject.toml only_mutate) changed" >&2
    exit 0
fi

# yanarm_core/body/clearance.py -> yanarm_core.body.clearance.*  (mutmut's mutant names)
globs=$(for m in $modules; do [ -f "$m" ] && echo "$m" | sed 's|/|.|g; s|\.py$|.*|'; done)
echo "mutation: $(echo "$globs" | wc -w) module(s):" $globs >&2

# Every mutant is a fresh test session: keep the body's distance grid across them.
mkdir -p mutants/sdf-cache
export YANARM_TEST_SDF_CACHE="$PWD/mutants/sdf-cache"
unset PYTHONPATH  # mutmut puts its mutated copy first on the path; nothing may shadow it
# shellcheck disable=SC2086  # one argument per glob
nice -n 19 "$MUTMUT" run --max-children "$CHILDREN" $globs || true
"$PY" scripts/mutation_table.py --judged docs/TESTING.md $globs
