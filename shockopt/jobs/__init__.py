"""The jobs: ``design`` (optimal or reverse) and ``sweep`` (parameter studies)."""
