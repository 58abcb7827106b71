"""Session 14 (meas11): mutmut 3.8.1's generation steps only (as session 13's /tmp/mut-s13-generate.py: copy_src_dir,
copy_also_copy_files, setup_source_paths, create_mutants(2)), with config().only_mutate set to
["wheelbot_cas/verify/*"] in memory (the copy's pyproject.toml is left unchanged): only verify's files are mutated,
every other file is copied as is. Run in the measurement copy: python /tmp/mut-s14-generate.py"""

import os
from pathlib import Path

import mutmut.__main__ as mm  # sets the start method to fork, as `mutmut run`
from mutmut.configuration import config
from mutmut.mutation.trampoline import set_mutant_under_test
from mutmut.utils.file_utils import copy_also_copy_files, copy_src_dir, setup_source_paths

set_mutant_under_test("mutant_generation")
config().only_mutate = ["wheelbot_cas/verify/*"]
print("only_mutate", config().only_mutate, "also_copy", config().also_copy, flush=True)
os.makedirs(Path("mutants"), exist_ok=True)
copy_src_dir()
copy_also_copy_files()
setup_source_paths()
stats = mm.create_mutants(2)
print(stats, flush=True)
