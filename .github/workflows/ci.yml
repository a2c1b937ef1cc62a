# Mirrors .ci/run (the authoritative CI script). Real-data tests need the
# shared data folder beside the checkout (../shared/data) or CQHB_DATA; when
# it is absent they print that they skip.
name: ci
on: [push, pull_request]
jobs:
  ci:
    runs-on: ubuntu-latest
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
        with:
          components: rustfmt, clippy
      - run: bash .ci/run
