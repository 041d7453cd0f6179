"""``python -m fuzzloc``: the ``fuzzloc`` command, for an environment whose scripts are not on the PATH."""

from fuzzloc.cli import main

if __name__ == "__main__":
    main(prog_name="fuzzloc")  # the name its help and messages give, as the console command
