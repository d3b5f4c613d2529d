"""fitting: the inverse layer of tsjax (fits birefringence, thickness and optic-axis
orientation to micrographs, and ranks candidate minerals). It imports `tsjax`; `tsjax`
never imports it. Its contents arrive with their own issue."""
