"""Several batch calls at once with AsyncClient; each batch is chunked under the server's limits."""

import asyncio

import numpy as np

import versor


async def main() -> None:
    q = np.random.default_rng(7).normal(size=(100_000, 4))  # not unit: normalised by versor
    async with versor.AsyncClient() as c:
        matrices, angles = await asyncio.gather(
            c.convert(from_="quaternion", to="matrix", data=q),
            c.magnitude_batch(quaternions=q),
        )
    print(matrices.data.shape, angles.shape, bool((angles >= 0).all() and (angles <= np.pi).all()))


asyncio.run(main())
