"""Probabilistic certificates: a design on N fresh plants of the ``[uncertainty]`` box.

``settings`` (the ``[certificate]`` section), ``stats`` (the Clopper-Pearson
bound and the sample size), ``draw`` (the certificate's own stream of plants and
noise), ``run`` (:func:`~toolbox.certificate.run.certify`) and ``result``
(:class:`~toolbox.certificate.result.CertificateResult`). Nothing is imported
here, so that ``toolbox.config`` can load the settings alone.
"""
