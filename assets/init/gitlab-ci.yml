# ameoba's collision regression checks (scenes/regression). Written by `ameoba init`.
# The pin is AMEOBA_REV, a commit of ameoba: the cache key holds it and the toolchain, so
# moving the pin (or the image's toolchain) builds ameoba anew and an unchanged pin reuses
# the binary.
ameoba-check:
  image: rust:@RUST_VERSION@
  variables:
    AMEOBA_GIT: @AMEOBA_GIT@
    AMEOBA_REV: @AMEOBA_REV@
  cache:
    key: ameoba-rust-@RUST_VERSION@-$AMEOBA_REV
    paths:
      - .ameoba/
  script:
    - test -x .ameoba/bin/ameoba || cargo install --locked --git "$AMEOBA_GIT" --rev "$AMEOBA_REV" --root .ameoba ameoba
    - @CHECK@
  artifacts:
    when: always
    reports:
      junit: report.xml
    paths:
      - report.xml
      - report.json
      - recordings/
