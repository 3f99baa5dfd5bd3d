"""One-off conversions of stored results, kept as the provenance of what they converted."""
