"""`fit_orthoscopic_map`: the c-axis of every pixel of a section, and its grains (this
``__init__`` imports nothing).
"""
