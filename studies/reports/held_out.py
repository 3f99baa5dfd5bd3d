"""Report of the held-out study (being written)."""

def report(results):
    return []
