# ameoba's collision regression checks (scenes/regression), on every push and pull request.
# Written by `ameoba init`. The pin is AMEOBA_REV, a commit of ameoba: the cache key below
# holds it and the toolchain, so moving the pin (or the toolchain) builds ameoba anew and
# an unchanged pin reuses the binary.
name: ameoba-check
on:
  push:
  pull_request:
permissions:
  contents: read
  checks: write
env:
  AMEOBA_GIT: @AMEOBA_GIT@
  AMEOBA_REV: @AMEOBA_REV@
  RUST_TOOLCHAIN: "@RUST_VERSION@"
jobs:
  check:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - name: Rust toolchain
        run: |
          rustup toolchain install "$RUST_TOOLCHAIN" --profile minimal
          rustup default "$RUST_TOOLCHAIN"
      - name: Cache the ameoba binary
        id: cache
        uses: actions/cache@v4
        with:
          path: .ameoba
          key: ameoba-${{ runner.os }}-rust-${{ env.RUST_TOOLCHAIN }}-${{ env.AMEOBA_REV }}
      - name: Install ameoba
        if: steps.cache.outputs.cache-hit != 'true'
        run: cargo install --locked --git "$AMEOBA_GIT" --rev "$AMEOBA_REV" --root .ameoba ameoba
      - name: Check
        run: @CHECK@
      - name: Publish the JUnit report
        if: always()
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: report.xml
      - name: Keep the report and the failing scenes' recordings
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: ameoba-check
          path: |
            report.xml
            report.json
            recordings/
          if-no-files-found: ignore
