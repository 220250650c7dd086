# SO(3) grid of the flat readout (readout.method=flat)
kind: healpix
level: 5
