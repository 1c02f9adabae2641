"""
The reference's five published designs and their 40 deg turn times (SPEC section 12).

The identification data of the maneuver model (docs/identification.md 13.5): each design as its
changes from the nominal vehicle, with the minimum time of the reference's 40 deg heading change.
"""

#: name -> (design changes from the nominal, the reference's turn time in s).
REFERENCE_DESIGNS = {
    'nominal': ({}, 4.9927),
    'A1': ({'cavitator_diameter': 0.0404, 'speed': 172.0734}, 5.5508),
    'B_active': ({'cavitator_diameter': 0.0432, 'speed': 175.8683}, 5.4764),
    'A2': (
        {
            'cavitator_diameter': 0.0400,
            'fin_span': 0.1500,
            'fin_root_x': 2.2975,
            'radius': 0.0957,
            'length': 4.0823,
            'cone_length': 0.4082,
            'aft_length': 0.0798,
            'speed': 112.4102,
        },
        3.8070,
    ),
    'C_active': (
        {
            'cavitator_diameter': 0.0412,
            'fin_span': 0.1508,
            'fin_root_x': 2.4486,
            'radius': 0.0943,
            'length': 4.1244,
            'cone_length': 0.4370,
            'aft_length': 0.1013,
            'speed': 112.7372,
        },
        4.3612,
    ),
}


def reference_design(name):
    """
    One of the reference's designs as a full design dict (the nominal's values elsewhere).

    Parameters
    ----------
    name : str
        A key of `REFERENCE_DESIGNS`.

    Returns
    -------
    dict
        Every design input, SI units.
    """
    from scmdao.geometry.design import nominal_design

    return {**dict(nominal_design()), **REFERENCE_DESIGNS[name][0]}
