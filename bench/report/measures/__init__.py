"""The report's measures, in the order REPORT.md shows them: the one place a measure is registered.
Each name is a module of this package (see common.py for what a module defines)."""

MEASURES = [
    # speed against error
    "densfield",     # DensFields: p x interpolation, error as POV-Ray reads the df3 against bytes and time
    "isosurface",    # Listing 9's isosurface: trace() against the exact surface, per precision and interpolation
    "quantize",      # the df3 quantizer: speed against memcpy, error against its bound
    "mesh",          # marching cubes: accuracy against h^2/8R, digits written, whole process against VTK
    "simplify",      # the mesh simplified within a distance bound: triangles, error, POV-Ray's parse time
    "streamlines",   # VectorField streamlines: points/s against radius error, per step, against vtkStreamTracer
    "surface",       # free surfaces: band bytes against dense bytes, volume error against the fill-level sum
    "cells",         # CellFields: objects, parse time and memory, merged against one box per cell
    "objects",       # rigid objects: the adaptor per object, the Objects stage per frame, POV-Ray's parse time
    # how cost grows
    "adaptor",       # the adaptor's time per frame against the bytes shipped, with a memcpy line
    "ingest",        # ingest MB/s against frame size: raw ZeroMQ, the server, adaptor to server end to end
    "curve",         # CURVE against plaintext: ingest rate and the solver's cost per frame
    "stall",         # server gone or stalled: the solver's cost per frame, frames lost, close
    "assembly",      # frame assembly against rank count and frame bytes
    "cluster",       # K server processes: ingest and stages against K, bytes exchanged, publish; 10 000 ranks modelled
    "insitu",        # the solver's cost per frame: streamed against written in situ
    "soak",          # the soak's RSS over time
    "render",        # povray processes against Slurm jobs; the live preview against a full picture
    "fuzz",          # the fuzz targets' executions
    "walberla",      # a waLBerla app: povstream's share of the run against waLBerla's VTK output
]
