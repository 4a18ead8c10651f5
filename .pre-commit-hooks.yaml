# pre-commit hooks that ggc offers to other projects (https://pre-commit.com).
# In a project's .pre-commit-config.yaml:
#
#   repos:
#     - repo: https://github.com/ggc-robotics/ggc
#       rev: v0.1.0
#       hooks:
#         - id: ggc-verify
#
# Each changed .gg or rules.json file is verified on its own (python -m ggc.commands.hook, which
# prints ggc verify's text report); a failing property, an input error or an undecided run
# (state limit) blocks the commit.
- id: ggc-verify
  name: ggc verify
  description: prove that each grammar's rule set assembles its target (exhaustive model checking)
  entry: python -m ggc.commands.hook
  language: python
  files: '(\.gg|rules\.json)$'
  require_serial: false
  pass_filenames: true
  # Options for every file (--modules, --max-states, --forward-only, --strict, --all-n,
  # --target, --start; e.g. [--strict, --all-n]); the files come from pre-commit.
  args: []
