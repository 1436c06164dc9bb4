"""Physical constants and unit conversions: the one home of each (standard library only).

========  ==================  ===================================================
name      value               source
========  ==================  ===================================================
``G_N``   9.80665 m/s^2       standard gravity (CGPM 1901, exact)
``MPH``   0.44704 m/s         one mile per hour (international mile, exact)
``INCH``  0.0254 m            one inch (international yard and pound, 1959, exact)
``LB``    0.45359237 kg       one pound mass (international yard and pound, exact)
========  ==================  ===================================================

Examples
--------
>>> round(30.0 * MPH, 6), round(2230.0 / 2 * LB, 3)
(13.4112, 505.755)
"""

#: Standard gravity [m/s^2].
G_N = 9.80665
#: One mile per hour [m/s].
MPH = 0.44704
#: One inch [m].
INCH = 0.0254
#: One pound (mass) [kg].
LB = 0.45359237
