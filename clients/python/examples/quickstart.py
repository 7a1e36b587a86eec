"""The quickstart of clients/python/README.md (suite/test_readme.py runs it, compares its output)."""

import numpy as np

import versor

with versor.Client() as c:  # $VERSOR_URL, default http://127.0.0.1:8080
    q = c.from_axis_angle(axis=[1, 0, 0], angle=90, degrees=True)  # w, x, y, z
    print(q.round(6).tolist())
    print(c.rotate_vector(q=q, v=[0, 1, 0]).round(6).tolist())

    m = np.array([np.eye(3), [[1, 0, 0], [0, 0, -1], [0, 1, 0]]])  # (2, 3, 3)
    print(c.convert(from_="matrix", to="quaternion", data=m).data.round(6).tolist())
    xyzw = c.convert(from_="matrix", to="quaternion", data=m, scalar_first=False).data
    print(xyzw.round(6).tolist())  # scipy's default order

    try:
        c.normalize(q=[0, 0, 0, 0])
    except versor.InvalidQuaternion as e:
        print(e.code, e.field, e.status)
