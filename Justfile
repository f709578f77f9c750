# brittle — tasks. `just --list` shows them.

# Run a shipped study (studies/NAME.toml) into results/NAME/; extra args go to `brittle study`.
study NAME *ARGS:
    cargo run --release --quiet -- study {{NAME}} {{ARGS}}

# Run one scene file and print its result.
run SCENE *ARGS:
    cargo run --release --quiet -- run {{SCENE}} {{ARGS}}

# The test suite (release: physics tests need optimised code); nextest when installed.
test:
    if cargo nextest --version >/dev/null 2>&1; then cargo nextest run --workspace --release; else cargo test --workspace --release; fi

# Bond-steps per second and runs per minute (medians); FILTER picks the lines whose name holds it.
bench *FILTER:
    cargo run --release --quiet -p brittle-ensemble --example bench -- {{FILTER}}

# The accuracy-versus-cost study.
accuracy:
    cargo run --release --quiet -- study accuracy-cost

# Cost and peak memory of one run against grid size, with the fitted exponent.
scaling *SIZES:
    cargo run --release --quiet -p brittle-ensemble --example scaling -- {{SIZES}}
