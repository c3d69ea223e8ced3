"""The paper's experiments as campaigns: Table 2 (benchmark functions) and Table 5 (the DEM maps).
"""
