#!/usr/bin/env bash
# Mutation testing of the core crate with cargo-mutants: every function of crates/jointload
# (the stages, the algorithms, the contributions, the frames, the model's validation, the
# driver) is mutated in turn and the workspace's Rust tests must catch each mutant.
# paper.rs is left out: it is the tests' oracle, not code the results come from.
#
#   bash scripts/mutants.sh                       # everything (about 3,100 mutants: many hours on 2 cores)
#   bash scripts/mutants.sh --shard 3/16          # one part of 16 (run the parts on several machines)
#   bash scripts/mutants.sh -f crates/jointload/src/frames.rs   # one file
#   MUTANTS_TESTS="optimisation fuzz_corpus" bash scripts/mutants.sh \
#       -f crates/jointload/src/optimisation.rs                  # with the binaries that reach it
#
# MUTANTS_SKIP_BASELINE=1 skips the unmutated run of the suite made first (see below).
# Results go to mutants.out/ (caught.txt, missed.txt, timeout.txt, unviable.txt). Mutants that
# cannot change any output are listed, with the reason, in scripts/mutants-equivalent.txt;
# `python3 scripts/mutants-score.py mutants.out` gives the score against that list.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked
# Each mutant is an incremental debug rebuild of the crate and a relink of every test binary:
# without debug info, and with lld when it is installed, that takes about 13 s here instead of
# 27 s (2-core machine, one function body changed in model.rs).
export CARGO_PROFILE_DEV_DEBUG=0 CARGO_PROFILE_TEST_DEBUG=0
# The property tests' cases: the same for every mutant (and for the unmutated baseline, which
# must pass them), and nothing written to the proptest-regressions files. cargo-mutants builds
# every mutant in one copy of the tree, so a failing case saved for one mutant would be
# replayed against all the later ones; a saved case that fails the unmutated code too (a
# tolerance a random case can cross) then marks every later mutant caught. That happened
# in the runs of 2026-12-23/24, whose counts are void.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261224}" PROPTEST_DISABLE_FAILURE_PERSISTENCE=1
if command -v ld.lld >/dev/null; then
    export RUSTFLAGS="${RUSTFLAGS:-} -C link-arg=-fuse-ld=lld"
fi
# The tests are the Rust tests of tests/ (`--tests`: the core crate has no unit tests and
# builds no test harness, see its Cargo.toml). The doctests, usage examples, are left out:
# they ran on every mutant no test caught. `cargo test` (the README's command, and CI) still
# runs them.
#
# cargo-mutants' own baseline (the unmutated tree) runs only the mutated package's tests, not
# the suite's: a suite test that fails unmutated would then "catch" every mutant. So the suite
# is run here first, with the same cases, and the run stops if it fails.
extra=()
# MUTANTS_QUICK=1 is a first pass. It builds the workspace's own crates without optimisation
# (the dependencies keep their test-profile settings): a mutant of lanes.rs, whose code every
# test binary inlines, then builds in about 7 s instead of 26 s. And it leaves out the eight
# tests that take most of a mutant's test time (each over 0.4 s: large batches on several
# threads, a trajectory of static optimisation, the interruption timings). A mutant one of
# the other tests catches is caught by the suite; the ones it misses must be run again
# without MUTANTS_QUICK, by name, and only that second run counts them:
#
#   MUTANTS_QUICK=1 bash scripts/mutants.sh -f FILE -o quick
#   bash scripts/mutants.sh -f FILE -o full \
#       --re "^(?:$(sed 's/[^A-Za-z0-9]/./g' quick/mutants.out/missed.txt | paste -sd'|'))\$"
#   python3 scripts/mutants-score.py quick/mutants.out full/mutants.out   # the last run wins
quick=""
[ "${MUTANTS_QUICK:-}" = 1 ] && quick=1
quick_config=()
if [ -n "$quick" ]; then
    export CARGO_PROFILE_TEST_OPT_LEVEL=0
    quick_config=(--config 'profile.test.package."*".opt-level=1')
fi
# MUTANTS_TESTS="optimisation fuzz_corpus" builds and runs only those test binaries of tests/
# (names separated by spaces) for each mutant, instead of every one. That is the whole suite
# for a file whose code only those binaries reach: optimisation.rs is called by static
# optimisation alone, which tests/optimisation.rs calls and tests/fuzz_corpus.rs reaches
# through src/fuzzing.rs (grep both tests/ and src/ before using it for another file). A
# mutant then takes about half the time (see the README). With every
# binary that reaches the file named, its counts stand without a second run; a run with
# fewer counts its caught ones, and its missed ones must be run again with the others. Choose the file
# with -f, not --re: cargo-mutants 27.1 applies neither --re nor --exclude-re to its
# struct-field deletion mutants (its issue #632), so a --re run would also test those of
# every other file, against too few tests.
selected=(--tests)
if [ -n "${MUTANTS_TESTS:-}" ]; then
    case " $* " in
        *" -f "* | *" --file "* | *" --file="*) ;;
        *) echo "MUTANTS_TESTS needs the file(s) named with -f (see the comment above)" >&2; exit 2 ;;
    esac
    selected=()
    read -ra names <<<"$MUTANTS_TESTS"
    for t in "${names[@]}"; do selected+=(--test "$t"); done
    # cargo-mutants' own baseline builds the mutated package's tests only, which has no test
    # binaries of tests/: it would fail. The script's baseline below runs the selected ones.
    # Without a baseline cargo-mutants sets no timeout of its own (and ignores
    # --minimum-test-timeout), so one is given.
    extra+=(--baseline=skip --timeout 120)
fi
targets=()
for a in "${selected[@]}"; do targets+=("--cargo-arg=$a"); done
if [ -z "${MUTANTS_SKIP_BASELINE:-}" ]; then
    echo "baseline: the workspace's Rust tests (${selected[*]}), unmutated" >&2
    CARGO_TARGET_DIR=target/mutants-baseline cargo test -q "${quick_config[@]}" \
        --package jointload --package jointload-suite "${selected[@]}" \
        || { echo "the unmutated tree fails its tests: no mutant can be judged" >&2; exit 1; }
fi
if [ -n "$quick" ]; then
    extra+=(--cargo-arg=--config --cargo-arg='profile.test.package."*".opt-level=1' --cargo-test-arg=--)
    for slow in threads_give_bit_identical joint_subsets_and_threads_give_the_same_entries \
        trajectory_through_changing_active_sets_is_optimal_everywhere \
        an_interrupted_batch_has_written_the_samples parts_shrink_when_slow \
        threads_are_checked_at_growing_intervals; do
        extra+=(--cargo-test-arg=--skip "--cargo-test-arg=$slow")
    done
fi
cargo mutants --package jointload \
    --test-package jointload --test-package jointload-suite "${targets[@]}" \
    --exclude crates/jointload/src/paper.rs \
    --minimum-test-timeout 120 \
    "${extra[@]}" "$@"
