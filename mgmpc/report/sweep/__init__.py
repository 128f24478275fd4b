"""The report of a sweep: scan its records, aggregate them, tables, figures, verdicts."""
