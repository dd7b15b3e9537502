# Sourced by the A/B scripts here: sets `root` (the repository's top level) and `work` (a
# scratch directory, removed with the worktrees on exit), and defines `probe WHAT NAME`,
# which puts a staams_probe binary at "$work/NAME", WHAT being a probe binary (a path) or a
# git revision of this repository (built from a temporary worktree into `target/ab`; `.` is
# the working tree as it is, built in `target`).
root=$(git -C "$(dirname "${BASH_SOURCE[0]}")" rev-parse --show-toplevel)
work=$(mktemp -d)
trap 'rm -rf "$work"; git -C "$root" worktree prune' EXIT
probe() {
    local what=$1 name=$2
    if [ -f "$what" ]; then
        cp "$what" "$work/$name"
        return
    fi
    if [ "$what" = "." ]; then
        # the working tree in its own target directory: cargo compares the files a build
        # read by their paths inside the package and their times, so a build of a fresh
        # worktree in `target/ab` looked newer than the working tree's older files, and `.`
        # after a revision got the revision's binary
        (cd "$root" && cargo build -q --release --example staams_probe -p duet-planner)
        cp "$root/target/release/examples/staams_probe" "$work/$name"
        return
    fi
    local src=$work/src-$name
    git -C "$root" worktree add -q --detach "$src" "$what"
    # one target directory for every revision built (kept: its dependencies are reused;
    # a worktree's files are checked out fresh, so newer than what was built before)
    (cd "$src" && CARGO_TARGET_DIR=$root/target/ab \
        cargo build -q --release --example staams_probe -p duet-planner)
    cp "$root/target/ab/release/examples/staams_probe" "$work/$name"
}
