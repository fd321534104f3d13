behavior:
  glob_fail_fast: false
