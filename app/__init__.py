"""The bogie-lab service (FastAPI jobs API, worker pool, job store): see issue 6.

Nothing lives here yet; the package exists so that the project layout and its import contract
(``bogie`` never imports ``app``) hold from the start.
"""
