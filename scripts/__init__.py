"""Tools run from the repository root, outside the library: `python -m scripts.bench`
(make bench) and `python -m scripts.readme` (splices generated tables into the docs)."""
