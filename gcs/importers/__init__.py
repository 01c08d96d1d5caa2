"""Readers of the files an operator has, turned into map layers (ground station only).

``dem``: terrain from GeoTIFF (any CRS, through rasterio / GDAL) and SRTM ``.hgt`` files;
``grib``: wind from GRIB2 forecasts (ecCodes); ``openair``, ``ed269``, ``geojson``: airspace;
``checks``: the sanity checks that refuse a wrong map before it is written. Each module imports
its heavy library inside its functions, so importing this package costs nothing, and nothing here
is ever imported by ``onboard`` (tested). Bad input raises `shared.maps.MapError` naming the file,
the feature and the field.
"""
