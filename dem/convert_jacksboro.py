"""Regenerate gcs_planner/data/dem/jacksboro_fault.asc (+ .prj) from matplotlib's USGS sample DEM.

Run with `python dem/convert_jacksboro.py`; the output is byte-for-byte what the package ships.
"""

from pathlib import Path

import matplotlib.cbook as cbook
import numpy as np

WGS84_WKT = (
    'GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],'
    'PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433],AUTHORITY["EPSG","4326"]]'
)


def main() -> None:
    dem = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(dem["elevation"], dtype=np.int16)  # row 0 is the northern edge
    rows, cols = z.shape
    cell = float(dem["dx"])
    south = min(float(dem["ymin"]), float(dem["ymax"]))  # the npz's "ymin" is the top edge
    out = Path(__file__).resolve().parents[1] / "gcs_planner" / "data" / "dem" / "jacksboro_fault.asc"
    header = (
        f"ncols {cols}\nnrows {rows}\nxllcorner {float(dem['xmin']):.10f}\n"
        f"yllcorner {south:.10f}\ncellsize {cell:.12f}\nNODATA_value -32768\n"
    )
    body = "\n".join(" ".join(str(v) for v in row) for row in z)
    out.write_text(header + body + "\n", encoding="ascii")
    out.with_suffix(".prj").write_text(WGS84_WKT + "\n", encoding="ascii")


if __name__ == "__main__":
    main()
