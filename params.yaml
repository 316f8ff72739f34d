# Parameters DVC tracks for `dvc repro` (the Hydra configs under conf/ are tracked as dependencies).
profile: full   # full: paper scale (make run); smoke: seconds (tests)
