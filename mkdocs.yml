# The reference as a site: `mkdocs build --strict --site-dir .cache/site` (run by `make test`, so a
# broken link fails) or `mkdocs serve`. The same pages ship with the package: `aros-bench docs TOPIC`.
site_name: aros-bench
site_description: Re-run, check and extend the ARoS human-like reach-to-grasp optimization benchmark
docs_dir: docs
site_dir: .cache/site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
# docs/ is also the Python package aros_bench.docs; its module is not a page.
exclude_docs: |
  __init__.py
  __pycache__/
# Links to the rest of the repository (configs/, problems/, the package's source) are checked there
# and shown unlinked on the site.
hooks:
  - scripts/mkdocs_hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Reference:
      - The model: model.md
      - The harness: harness.md
      - Pb in continuous time: continuous.md
      - Human-likeness: motion.md
      - Sweeps on Dask: distributed.md
      - Global optima of Pa: global.md
  - Results:
      - Tables 1–2: results.md
      - Table 3, continuous time: continuous-results.md
      - Table 4, profiles, the suite: verdicts.md
      - Speed: speed.md
      - SNOPT at its defaults: snopt.md
