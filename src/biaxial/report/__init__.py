"""What the workflow shows: ``figures`` (Figs. 3-7), ``tables`` (Tables 1-2, sweep tables, the
one CSV and Markdown writer) and ``studies`` (each study's readable index of its points)."""
