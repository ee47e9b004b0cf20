"""
Fig. 1: B-spline basis functions
================================

The paper's Figure 1. In[1]-In[2] plot the basis function of index 2 and
degree 2 over the knot vector U = {0, 0, 0, 1, 2, 3, 3, 3},
``BSplineBasis[{2, U}, 2, u]``; In[3]-In[4] plot the tensor product
``BSplineBasis[{2, U}, 2, u] BSplineBasis[{2, V}, 2, v]`` with V = U.
"""

import bsolid
from bsolid import plot

U = [0, 0, 0, 1, 2, 3, 3, 3]

# %%
# In[1]: one basis function, a matplotlib Figure.
fig = plot.plot_basis(2, U, 2)

# %%
# Its values at a few parameters, as ``BSplineBasis[{2, U}, 2, t]`` gives them.
bsolid.basis(2, U, 2, [0.5, 1.5, 2.5])

# %%
# In[3]: the tensor product as a surface, with Plot3D's box ratios {1, 1, 0.4}.
scene = plot.plot_tensor_basis(2, U, 2)
