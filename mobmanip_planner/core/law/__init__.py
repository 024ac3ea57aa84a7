"""The planning law: transversality (11), error (12)-(13), law (26), compiled (``planning_law``)."""
