<!-- matpreview's preview object: frosted glass (Beckmann, alpha 0.15, eta 1.5). -->
<bsdf type="roughdielectric">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.15"/>
    <float name="int_ior" value="1.5"/>
</bsdf>
