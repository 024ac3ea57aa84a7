"""The figures of ``mobmanip-plot``: a recorded run as arrays (``run_data``) and the paper's figures
drawn from it (``figures``)."""
