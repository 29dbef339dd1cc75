"""What a scientist reads: the HTML reports of each kind of experiment and of a batch, the
figures of the fits, the comparison with a simulation or the model, and the paper's figure
reproductions (written into the committed ``reports/`` folder by ``make figures``).
"""
