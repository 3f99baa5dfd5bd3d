"""(being written)"""

def report(results):
    return []
