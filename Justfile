# brittle — tasks. `just --list` shows them.

# Run a shipped study (studies/NAME.toml) into results/NAME/; extra args go to `brittle study`.
study NAME *ARGS:
    cargo run --release --quiet -- study {{NAME}} {{ARGS}}

# Any brittle command, built in release: `just brittle check studies/hammer.toml`.
brittle *ARGS:
    cargo run --release --quiet -- {{ARGS}}

# A lattice's own fracture toughness by the K-field test (a specimen file; extra args to `brittle toughness`).
toughness FILE *ARGS:
    cargo run --release --quiet -- toughness {{FILE}} {{ARGS}}

# K_IC against density for the triangular lattice and the honeycomb into results/lattice-toughness/.
lattice-toughness *ARGS:
    cargo run --release --quiet -- toughness studies/toughness/triangular-frame.toml studies/toughness/honeycomb-frame.toml studies/toughness/honeycomb-paper.toml --widths 0.01,0.02,0.05,0.1,0.15,0.2,0.25 --out results/lattice-toughness {{ARGS}}

# K_IC and the resistance after 10 breaks against node perturbation, 10 realisations a level, into results/toughness-disorder/.
toughness-disorder *ARGS:
    cargo run --release --quiet -- toughness studies/toughness/honeycomb-frame.toml --levels 0,0.04,0.08,0.12,0.16 --realisations 10 --grow 10 --out results/toughness-disorder {{ARGS}}
    cargo run --release --quiet -- toughness studies/toughness/triangular-frame.toml --levels 0,0.04,0.08,0.12,0.16,0.2 --realisations 10 --grow 10 --out results/toughness-disorder {{ARGS}}

# Every lattice's crack-speed curve v(Δ) (studies/speed-curves-*.toml) and their plot in results/speed-curves/ (--quick: the reduced variants).
speed-curves *ARGS:
    #!/usr/bin/env bash
    set -euo pipefail
    cargo build --release --quiet
    quick=""; for a in {{ARGS}}; do [ "$a" = "--quick" ] && quick="-quick"; done
    dirs=()
    for s in square triangular honeycomb-paper honeycomb-frame honeycomb-frame-damped foam; do
        target/release/brittle study speed-curves-$s {{ARGS}}
        dirs+=("results/speed-curves-$s$quick")
    done
    target/release/brittle speed-curves "${dirs[@]}" --out "results/speed-curves$quick"

# Put `brittle` on the PATH (~/.cargo/bin), built in release.
install:
    cargo install --locked --path .

# Run one scene file and print its result.
run SCENE *ARGS:
    cargo run --release --quiet -- run {{SCENE}} {{ARGS}}

# A lattice's own elastic constants and wave speeds (a scene or study file; extra args to `brittle properties`).
properties FILE *ARGS:
    cargo run --release --quiet -- properties {{FILE}} {{ARGS}}

# Tests that need what not every machine has are ignored (counted as skipped) unless it is here,
# each need by its own name prefix: slurm_ (SLURM_CONF naming a running Slurm), browser_
# (chromedriver on the PATH), root_ (root, for a tmpfs), loopfs_ (root, mkfs.ext4, a free loop device).
# The test suite in release (nextest when installed); the tests whose needs are here run too.
test:
    #!/usr/bin/env bash
    set -euo pipefail
    skip=()
    [ -n "${SLURM_CONF:-}" ] || skip+=("test(/^slurm_/)")
    command -v chromedriver >/dev/null 2>&1 || skip+=("test(/^browser_/)")
    [ "$(id -u)" = 0 ] || skip+=("test(/^root_/)")
    { [ "$(id -u)" = 0 ] && command -v mkfs.ext4 >/dev/null 2>&1 && losetup -f >/dev/null 2>&1; } || skip+=("test(/^loopfs_/)")
    if cargo nextest --version >/dev/null 2>&1; then
        filter=()
        if [ ${#skip[@]} -gt 0 ]; then
            joined=$(IFS='|'; echo "${skip[*]}" | sed 's/|/ | /g')
            filter=(-E "not ($joined)")
        fi
        cargo nextest run --workspace --release --run-ignored all "${filter[@]}"
    else
        # cargo test has no per-test filter for ignored tests: the ignored ones run only when
        # every need is here.
        if [ ${#skip[@]} -eq 0 ]; then extra=(-- --include-ignored); else extra=(); fi
        cargo test --workspace --release "${extra[@]}"
    fi

# Bond-steps per second and runs per minute (medians); FILTER picks the lines whose name holds it.
bench *FILTER:
    cargo run --release --quiet -p brittle-ensemble --example bench -- {{FILTER}}

# The accuracy-versus-cost study; extra args go to `brittle study` (e.g. --out scratch/accuracy).
accuracy *ARGS:
    cargo run --release --quiet -- study accuracy-cost {{ARGS}}

# Cost and peak memory of one run against grid size, with the fitted exponent.
scaling *SIZES:
    cargo run --release --quiet -p brittle-ensemble --example scaling -- {{SIZES}}

# Where a strip study's time goes, piece by piece, on one thread (RUNS runs sampled from its plan, 60 by default).
profile STUDY *RUNS:
    cargo run --release --quiet -p brittle-ensemble --example profile -- {{STUDY}} {{RUNS}}

# Generated and mutated input for every parser, each target for SECONDS (120 by default).
fuzz SECONDS="120":
    BRITTLE_FUZZ_SECONDS={{SECONDS}} cargo nextest run --release --test fuzz --no-capture

# The service under load: a study alone and with 50 readers on its pages and event stream, alternated ROUNDS times.
serve-load ROUNDS="2" *ARGS:
    cargo build --release --quiet
    cargo run --release --quiet --example serve_load -- {{ROUNDS}} {{ARGS}}

# The service's pages over a study of N runs (10⁵ by default): indexing time and each page's median.
serve-pages N="100000":
    cargo build --release --quiet
    cargo run --release --quiet --example serve_pages -- {{N}}
