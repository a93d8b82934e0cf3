"""The closed loop's two moves and the controller's modes, as scenario files name them."""

# name in a scenario file -> the controller FMU's parameter mode
MODES = {"trapezoid": 3, "zvd": 2, "lqr": 1}
ELASTIC = "lqr-elastic"     # the lqr designed on the elastic linearization
MOVES = {  # drive, target input, start parameters, angles of the move's plane
    "girder": ("girder.y", "target.y", ("girder.y0",), ("rope1.thetaY", "rope2.thetaY")),
    "trolley": ("trolley1.x", "target.x", ("trolley1.x0", "trolley2.x0"), ("rope1.thetaX", "rope2.thetaX")),
}
