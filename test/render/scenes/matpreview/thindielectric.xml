<!-- matpreview's preview object: a thin pane of index 1.6, tinted in transmission. -->
<bsdf type="thindielectric">
    <float name="int_ior" value="1.6"/>
    <rgb name="specular_transmittance" value="0.9, 0.7, 0.5"/>
</bsdf>
