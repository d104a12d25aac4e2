"""From records to what a reader sees: table cells, tables, figures, profiles, the page, regression."""
