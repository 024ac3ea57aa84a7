"""Input and output of the core: scenario files (``scenario``), run statistics and summaries (``summary``)."""
