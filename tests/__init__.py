"""pedexo test suite (mirrors the package)."""
